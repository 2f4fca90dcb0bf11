"""Named pre-launch configurations."""

from __future__ import annotations

from fastapi import APIRouter, status

from ..schemas import ConfigIn, ConfigOut
from .deps import DatabaseDep, RowId

router = APIRouter(prefix="/configs", tags=["configs"])


def _body(config: ConfigIn) -> dict:
    return config.model_dump(exclude={"name"})


@router.post("", status_code=status.HTTP_201_CREATED)
def create(config: ConfigIn, db: DatabaseDep) -> ConfigOut:
    return ConfigOut(**db.create_config(config.name, _body(config)))


@router.get("")
def list_all(db: DatabaseDep) -> list[ConfigOut]:
    return [ConfigOut(**row) for row in db.list_configs()]


@router.get("/{config_id}")
def read(config_id: RowId, db: DatabaseDep) -> ConfigOut:
    return ConfigOut(**db.get_config(config_id))


@router.put("/{config_id}")
def update(config_id: RowId, config: ConfigIn, db: DatabaseDep) -> ConfigOut:
    return ConfigOut(**db.update_config(config_id, config.name, _body(config)))


@router.delete("/{config_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete(config_id: RowId, db: DatabaseDep) -> None:
    db.delete_config(config_id)

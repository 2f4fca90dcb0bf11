BODY = {"name": "battery A", "range_m": 11_000.0, "wind_mps": 12.0, "correction": True}


def test_create_list_read_update_delete(client):
    created = client.post("/api/v1/configs", json=BODY)
    assert created.status_code == 201
    config = created.json()
    assert config["name"] == "battery A" and config["range_m"] == 11_000.0
    assert [c["id"] for c in client.get("/api/v1/configs").json()] == [config["id"]]
    assert client.get(f"/api/v1/configs/{config['id']}").json() == config
    updated = client.put(f"/api/v1/configs/{config['id']}", json={**BODY, "wind_mps": 4.0})
    assert updated.status_code == 200 and updated.json()["wind_mps"] == 4.0
    assert client.delete(f"/api/v1/configs/{config['id']}").status_code == 204
    assert client.get(f"/api/v1/configs/{config['id']}").status_code == 404


def test_duplicate_name_is_409_and_keeps_the_first(client):
    first = client.post("/api/v1/configs", json=BODY).json()
    r = client.post("/api/v1/configs", json={**BODY, "wind_mps": 1.0})
    assert r.status_code == 409
    assert "battery A" in r.json()["detail"]
    assert client.get(f"/api/v1/configs/{first['id']}").json()["wind_mps"] == 12.0


def test_invalid_config_is_422_and_nothing_is_stored(client):
    r = client.post("/api/v1/configs", json={**BODY, "wind_mps": 99})
    assert r.status_code == 422 and r.json()["detail"].startswith("wind_mps:")
    assert client.get("/api/v1/configs").json() == []


def test_missing_config_is_404(client):
    assert client.get("/api/v1/configs/999").status_code == 404
    assert client.put("/api/v1/configs/999", json=BODY).status_code == 404
    assert client.delete("/api/v1/configs/999").status_code == 404

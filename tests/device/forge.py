"""What a hostile host can do to a CRC32: choose four bytes of a block so that its
CRC32 is any value it likes. CRC32 is affine over GF(2): for blocks of one length,
crc(a ^ b) = crc(a) ^ crc(b) ^ crc(0), so the 32 bits of four bytes are solved for
as a linear system."""

from __future__ import annotations

import struct
import zlib

from device.spec import PARAMETERS, block_bytes

INDEX = {p.name: p.index for p in PARAMETERS}


def forge_crc32(data: bytes, offset: int, target: int) -> bytes:
    """`data` with its bytes [offset, offset + 4) replaced so that its CRC32 is `target`."""

    def crc_with(bits: int) -> int:
        return zlib.crc32(data[:offset] + bits.to_bytes(4, "little") + data[offset + 4 :])

    base = crc_with(0)
    # Each free bit's effect on the CRC, reduced to a basis by its highest bit (GF(2)
    # elimination); `tag` records which free bits make up each basis vector.
    basis: dict[int, tuple[int, int]] = {}
    for i in range(32):
        effect, tag = crc_with(1 << i) ^ base, 1 << i
        while effect:
            top = effect.bit_length() - 1
            if top not in basis:
                basis[top] = (effect, tag)
                break
            effect, tag = effect ^ basis[top][0], tag ^ basis[top][1]
    want, chosen = target ^ base, 0
    while want:
        top = want.bit_length() - 1
        if top not in basis:
            raise ValueError("these four bytes cannot reach every CRC32")
        want, chosen = want ^ basis[top][0], chosen ^ basis[top][1]
    return data[:offset] + chosen.to_bytes(4, "little") + data[offset + 4 :]


def with_crc32(values: dict[str, float], target: int, name: str = "ground_pressure_hpa") -> dict:
    """`values` with the low four bytes of `name`'s double (its mantissa's lowest bits:
    a change in its 12th significant figure) chosen so that the block's CRC32 is `target`."""
    names = [p.name for p in PARAMETERS]
    block = block_bytes([values[n] for n in names])
    offset = 8 * INDEX[name]  # (little-endian: the double's first bytes are its lowest)
    forged = forge_crc32(block, offset, target)
    (value,) = struct.unpack_from("<d", forged, offset)
    return {**values, name: value}

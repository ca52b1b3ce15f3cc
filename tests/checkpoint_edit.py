#!/usr/bin/env python3
"""Edits a tsph checkpoint and writes it back with a valid CRC-32, so that tests can reach the
checks behind the checksum (indices, counts, step and time against the scene):

    checkpoint_edit.py FILE int KEY INDEX VALUE    set element INDEX of integer array KEY
    checkpoint_edit.py FILE real KEY INDEX VALUE   set element INDEX of real array KEY
    checkpoint_edit.py FILE keys                   list the entries

The format (engine/src/checkpoint.cpp): magic "TSPHCKPT", u32 version, u64 payload length,
payload, u32 CRC-32 (zlib) of the payload; the payload is three sections (text, reals, integers),
each a u64 count of (u64 key length, key, u64 element count, elements)."""
import struct
import sys
import zlib


def parse(data):
    assert data[:8] == b"TSPHCKPT", "not a tsph checkpoint"
    version, length = struct.unpack_from("<IQ", data, 8)
    payload = data[20:20 + length]
    pos = 0
    sections = []
    for size in (1, 8, 8):  # text bytes, doubles, int64
        (n,) = struct.unpack_from("<Q", payload, pos)
        pos += 8
        entries = []
        for _ in range(n):
            (kl,) = struct.unpack_from("<Q", payload, pos)
            key = payload[pos + 8:pos + 8 + kl].decode()
            pos += 8 + kl
            (m,) = struct.unpack_from("<Q", payload, pos)
            pos += 8
            entries.append([key, pos, m])  # key, offset of the elements, count
            pos += m * size
        sections.append(entries)
    return version, payload, sections


def main():
    path, what = sys.argv[1], sys.argv[2]
    data = open(path, "rb").read()
    version, payload, (texts, reals, ints) = parse(data)
    if what == "keys":
        for name, entries in (("text", texts), ("real", reals), ("int", ints)):
            for key, _, m in entries:
                print(name, key, m)
        return
    key, index, value = sys.argv[3], int(sys.argv[4]), sys.argv[5]
    entries = ints if what == "int" else reals
    match = [e for e in entries if e[0] == key]
    if not match:
        sys.exit(f"no {what} array {key}")
    _, offset, m = match[0]
    assert 0 <= index < m, f"{key} has {m} elements"
    payload = bytearray(payload)
    if what == "int":
        struct.pack_into("<q", payload, offset + 8 * index, int(value))
    else:
        struct.pack_into("<d", payload, offset + 8 * index, float(value))
    out = data[:20] + bytes(payload) + struct.pack("<I", zlib.crc32(bytes(payload)) & 0xFFFFFFFF)
    open(path, "wb").write(out)


if __name__ == "__main__":
    main()

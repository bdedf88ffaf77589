#!/usr/bin/python3
"""Recompute the MAC and CRC of PROTOCOL.md's byte-by-byte test datagrams,
independently of the firmware: hashlib's BLAKE2b (libsodium's crypto_kdf and
crypto_generichash are BLAKE2b) and a bitwise CRC-32C."""
import hashlib, struct, sys

TEAM_KEY = bytes((0x40 + 7 * i) & 0xFF for i in range(32))

def mac_key(sender, receiver):
    subkey_id = (sender << 16) | receiver
    salt = struct.pack('<Q', subkey_id) + bytes(8)
    person = b'rlnk-mac' + bytes(8)
    return hashlib.blake2b(b'', digest_size=32, key=TEAM_KEY, salt=salt, person=person).digest()

def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF

def finish(covered, sender, receiver):
    tag = hashlib.blake2b(covered, digest_size=16, key=mac_key(sender, receiver)).digest()
    crc = crc32c(covered + tag)
    return tag, crc

def show(name, covered, sender, receiver):
    tag, crc = finish(covered, sender, receiver)
    print(name, 'MAC', ', '.join('0x%02X' % b for b in tag), 'CRC 0x%08X' % crc,
          ', '.join('0x%02X' % b for b in struct.pack('<I', crc)))

# Usage: protocol_vectors.py NAME SENDER RECEIVER HEX (the bytes before the MAC).
if __name__ == '__main__':
    # bytes before the MAC given as hex on the command line: sender receiver hex
    show(sys.argv[1], bytes.fromhex(sys.argv[4]), int(sys.argv[2]), int(sys.argv[3]))

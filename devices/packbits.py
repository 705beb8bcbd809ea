"""PackBits-style run-length coding of rows, as LIBIMG's run-length files
and the 8-bit frame buffer's RUNS command use it: a control byte ``c <= 127``
is followed by ``c + 1`` literal bytes, ``c >= 129`` by one byte repeated
``257 - c`` times; 128 is never used. Rows are coded apart."""

from __future__ import annotations


def encode_row(row: bytes) -> bytes:
    """One row: runs of three or more, or of two with no literal pending,
    become runs (at most 128); other bytes collect into literals."""
    out = bytearray()
    literal_start = index = 0
    length = len(row)

    def flush(end: int) -> None:
        for start in range(literal_start, end, 128):
            chunk = row[start : min(start + 128, end)]
            out.append(len(chunk) - 1)
            out.extend(chunk)

    while index < length:
        value = row[index]
        run = 1
        while index + run < length and row[index + run] == value and run < 128:
            run += 1
        if run >= 3 or (run == 2 and literal_start == index):
            flush(index)
            out += bytes((257 - run, value))
            index += run
            literal_start = index
        else:
            index += run
    flush(length)
    return bytes(out)


def encode_rows(data: bytes, width: int) -> bytes:
    """Rows of ``width`` bytes, each coded on its own."""
    return b"".join(encode_row(data[start : start + width]) for start in range(0, len(data), width))


def decode_rows(data: bytes, width: int, height: int) -> bytes:
    """Exactly ``height`` rows of ``width`` bytes; ``ValueError`` says why not."""
    out = bytearray()
    at = 0
    for row in range(height):
        end = len(out) + width
        while len(out) < end:
            if at >= len(data):
                raise ValueError(f"the data ends in row {row} of {height}")
            control = data[at]
            at += 1
            if control <= 127:
                count = control + 1
                if at + count > len(data) or len(out) + count > end:
                    raise ValueError(f"a literal of {count} bytes runs past row {row} or the data")
                out += data[at : at + count]
                at += count
            elif control == 128:
                raise ValueError("control byte 128 is not used")
            else:
                count = 257 - control
                if at >= len(data) or len(out) + count > end:
                    raise ValueError(f"a run of {count} bytes runs past row {row} or the data")
                out += bytes((data[at],)) * count
                at += 1
    if at != len(data):
        raise ValueError(f"{len(data) - at} bytes follow the last row")
    return bytes(out)

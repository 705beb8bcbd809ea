"""Runs portray commands under a file-size limit, many to a process: the
modules are imported once, and each command runs in a fork of this
process with RLIMIT_FSIZE set, its output captured through pipes (which
no file-size limit touches).

Protocol, one JSON object a line: in ``{"argv": [...], "cwd": DIR,
"limit": BYTES or null}``; out ``{"status": CODE or -SIGNAL, "stdout": ...,
"stderr": ...}``. Run with ``python -B``: an interpreter under a file-size
limit writes cut-short ``.pyc`` files that later imports fail on.
"""

from __future__ import annotations

import json
import os
import resource
import selectors
import sys
import traceback

# Imported before any fork, so that each command starts warm; none of them
# starts a thread (OpenBLAS is kept to one by OPENBLAS_NUM_THREADS=1).
import numpy  # noqa: F401
import OpenImageIO  # noqa: F401

import portray._core
import portray.cli
import portray.pictures


def _threads() -> int:
    return len(os.listdir("/proc/self/task")) if os.path.isdir("/proc/self/task") else 1


def _child(argv: list[str], cwd: str, limit: int | None, out: int, err: int) -> None:
    try:
        os.dup2(out, 1)
        os.dup2(err, 2)
        os.chdir(cwd)
        if limit is not None:
            hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))
        status = portray.cli.run(argv)
    except BaseException:
        traceback.print_exc()
        status = 99
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


def _collect(out: int, err: int) -> tuple[bytes, bytes]:
    chunks: dict[int, list[bytes]] = {out: [], err: []}
    selector = selectors.DefaultSelector()
    for descriptor in chunks:
        selector.register(descriptor, selectors.EVENT_READ)
    open_ends = set(chunks)
    while open_ends:
        for key, _ in selector.select():
            data = os.read(key.fd, 65536)
            if data:
                chunks[key.fd].append(data)
            else:
                selector.unregister(key.fd)
                open_ends.discard(key.fd)
    return b"".join(chunks[out]), b"".join(chunks[err])


def run_case(case: dict[str, object]) -> dict[str, object]:
    argv = [str(item) for item in case["argv"]]  # type: ignore[attr-defined]
    limit = case.get("limit")
    out_read, out_write = os.pipe()
    err_read, err_write = os.pipe()
    sys.stdout.flush()
    pid = os.fork()
    if pid == 0:
        os.close(out_read)
        os.close(err_read)
        _child(
            argv, str(case["cwd"]), limit if isinstance(limit, int) else None, out_write, err_write
        )
    os.close(out_write)
    os.close(err_write)
    stdout, stderr = _collect(out_read, err_read)
    os.close(out_read)
    os.close(err_read)
    _, wait_status = os.waitpid(pid, 0)
    status = os.WEXITSTATUS(wait_status) if os.WIFEXITED(wait_status) else -os.WTERMSIG(wait_status)
    return {
        "status": status,
        "stdout": stdout.decode("utf-8", "replace"),
        "stderr": stderr.decode("utf-8", "replace"),
    }


def main() -> None:
    if _threads() != 1:
        print(json.dumps({"fatal": f"{_threads()} threads before the first fork"}), flush=True)
        return
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        print(json.dumps(run_case(json.loads(line))), flush=True)


if __name__ == "__main__":
    main()

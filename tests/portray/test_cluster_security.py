"""A TLS render cluster only its owner can use: a throw-away certificate
authority (trustme), a real scheduler and worker started with Dask's own
command-line tools on 127.0.0.1, renders on them bit-identical to the
in-process one (certificates given as options, or in Dask's environment
variables), and clients without a certificate, or with one from another
authority, refused with one clear error and nothing written."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import socket
import ssl
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import trustme

from portray.distributed import TLS_SETTINGS, Cluster, ClusterError, TlsFiles, cluster_security
from portray.imageio import read_image

SCENES = Path(__file__).resolve().parents[2] / "scenes"
SCENE = str(SCENES / "glass8.scn")
SIZE = ("--size", "64x48", "--unit", "16")  # twelve work units


@dataclass(frozen=True)
class Certificates:
    """PEM files: the cluster's authority and what it signed, and an
    intruder's authority and certificate."""

    folder: Path
    ca: Path
    other_ca: Path

    def pair(self, role: str) -> tuple[Path, Path]:
        return self.folder / f"{role}.pem", self.folder / f"{role}-key.pem"

    def options(self, role: str = "client", ca: Path | None = None) -> list[str]:
        cert, key = self.pair(role)
        return ["--tls-ca-file", str(ca or self.ca), "--tls-cert", str(cert), "--tls-key", str(key)]


@pytest.fixture(scope="module")
def certificates(tmp_path_factory: pytest.TempPathFactory) -> Certificates:
    folder = tmp_path_factory.mktemp("certificates")
    authority, other = trustme.CA(), trustme.CA()
    authority.cert_pem.write_to_path(folder / "ca.pem")
    other.cert_pem.write_to_path(folder / "other-ca.pem")
    for role, signer in (
        ("scheduler", authority),
        ("worker", authority),
        ("client", authority),
        ("intruder", other),
    ):
        issued = signer.issue_cert(f"portray-{role}")
        issued.cert_chain_pems[0].write_to_path(folder / f"{role}.pem")
        issued.private_key_pem.write_to_path(folder / f"{role}-key.pem")
    return Certificates(folder, folder / "ca.pem", folder / "other-ca.pem")


@pytest.fixture(scope="module")
def scheduler(
    certificates: Certificates, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """A TLS scheduler and one single-thread worker, started as the docs
    say (docs/distributed.md, 'Securing a cluster'); yields the address."""
    folder = tmp_path_factory.mktemp("tls-cluster")
    address_file = folder / "scheduler.json"
    loopback = ["--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0"]
    dask = [sys.executable, "-I", "-m"]  # the `dask scheduler` and `dask worker` commands
    processes = [
        _start(
            folder,
            *dask,
            "distributed.cli.dask_scheduler",
            "--protocol",
            "tls",
            "--port",
            "0",
            "--scheduler-file",
            str(address_file),
            *loopback,
            *certificates.options("scheduler"),
        )
    ]
    try:
        address = _wait_for_address(address_file, processes[0])
        processes.append(
            _start(
                folder,
                *dask,
                "distributed.cli.dask_worker",
                address,
                "--nthreads",
                "1",
                *loopback,
                *certificates.options("worker"),
            )
        )
        _wait_for_a_worker(address, certificates)
        yield address
    finally:
        for process in processes:
            _stop(process)


def _start(folder: Path, *command: str) -> subprocess.Popen[bytes]:
    # Away from the checkout (-I, another folder), whose portray/ folder
    # has no compiled core and must not shadow the installed package; in a
    # session of its own, so that its worker processes stop with it.
    return subprocess.Popen(
        command,
        cwd=folder,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def _stop(process: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        process.wait(timeout=20)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=20)


def _wait_for_address(address_file: Path, process: subprocess.Popen[bytes]) -> str:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        assert process.poll() is None, "the TLS scheduler stopped"
        try:
            address: str = json.loads(address_file.read_text())["address"]
            return address
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            time.sleep(0.1)
    raise AssertionError("the TLS scheduler wrote no address in 60 s")


def _wait_for_a_worker(address: str, certificates: Certificates) -> None:
    cert, key = certificates.pair("client")
    tls = TlsFiles(str(certificates.ca), str(cert), str(key))
    deadline = time.monotonic() + 60
    with Cluster(address, timeout=10, tls=tls) as cluster:
        while not cluster.workers:
            assert time.monotonic() < deadline, "no worker joined the TLS scheduler in 60 s"
            time.sleep(0.1)


def _portray(*arguments: str, **environment: str) -> subprocess.CompletedProcess[str]:
    """``portray ARGUMENTS`` in a new interpreter, with none of Dask's TLS
    settings in its environment but those given."""
    clean = {
        name: value
        for name, value in os.environ.items()
        if not name.startswith("DASK_DISTRIBUTED__COMM__TLS__")
    }
    return subprocess.run(
        [sys.executable, "-I", "-m", "portray", *arguments],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
        env={**clean, **environment},
    )


@pytest.fixture(scope="module")
def in_process(tmp_path_factory: pytest.TempPathFactory) -> np.ndarray:
    output = tmp_path_factory.mktemp("in-process") / "here.exr"
    result = _portray("render", SCENE, "-o", str(output), *SIZE[:2])
    assert result.returncode == 0, result.stderr
    xyz: np.ndarray = read_image(output)[0]
    return xyz


def test_a_tls_cluster_renders_bit_identically_with_the_options(
    scheduler: str, certificates: Certificates, in_process: np.ndarray, tmp_path: Path
) -> None:
    output = tmp_path / "there.exr"
    result = _portray(
        "render", SCENE, "-o", str(output), *SIZE, "--scheduler", scheduler, *certificates.options()
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr.startswith(f"Dask scheduler {scheduler}: 1 worker, 1 thread;")
    assert np.array_equal(read_image(output)[0], in_process)


def test_a_tls_cluster_renders_with_dasks_own_configuration(
    scheduler: str, certificates: Certificates, in_process: np.ndarray, tmp_path: Path
) -> None:
    output = tmp_path / "there.exr"
    cert, key = certificates.pair("client")
    result = _portray(
        "render",
        SCENE,
        "-o",
        str(output),
        *SIZE,
        "--scheduler",
        scheduler,
        DASK_DISTRIBUTED__COMM__TLS__CA_FILE=str(certificates.ca),
        DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT=str(cert),
        DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY=str(key),
    )
    assert result.returncode == 0, result.stderr
    assert np.array_equal(read_image(output)[0], in_process)


def _refused(result: subprocess.CompletedProcess[str], output: Path, says: str) -> None:
    assert result.returncode == 1, result.stderr
    [line] = result.stderr.splitlines()
    assert line.startswith("portray: error: ") and says in line, line
    assert not output.exists()


def test_a_client_without_a_certificate_is_refused(scheduler: str, tmp_path: Path) -> None:
    output = tmp_path / "never.exr"
    result = _portray("render", SCENE, "-o", str(output), *SIZE, "--scheduler", scheduler)
    _refused(result, output, f"--scheduler {scheduler}: a TLS scheduler admits clients with")
    for named in ("--tls-ca-file", "--tls-cert", "--tls-key", "DASK_DISTRIBUTED__COMM__TLS__"):
        assert named in result.stderr


def test_the_scheduler_itself_refuses_a_connection_without_a_certificate(
    scheduler: str, certificates: Certificates
) -> None:
    # What portray refuses to try: TLS that trusts the cluster, but shows
    # no certificate of its own. The scheduler ends the connection.
    host, port = scheduler.removeprefix("tls://").rsplit(":", 1)
    context = ssl.create_default_context(cafile=str(certificates.ca))
    context.check_hostname = False
    with socket.create_connection((host, int(port)), timeout=10) as raw:
        try:
            with context.wrap_socket(raw) as connection:
                connection.sendall(b"\0" * 8)
                answer = connection.recv(1)
        except (ssl.SSLError, ConnectionError):
            answer = b""
    assert answer == b""


def test_a_certificate_from_another_authority_is_refused(
    scheduler: str, certificates: Certificates, tmp_path: Path
) -> None:
    output = tmp_path / "never.exr"
    base = ["render", SCENE, "-o", str(output), *SIZE, "--scheduler", scheduler]
    # The scheduler refuses the intruder's certificate...
    result = _portray(*base, *certificates.options("intruder"))
    _refused(result, output, f"the Dask scheduler at {scheduler} refused this client's")
    # ...and a client that trusts another authority refuses the scheduler.
    result = _portray(*base, *certificates.options("intruder", ca=certificates.other_ca))
    _refused(result, output, "has a certificate that --tls-ca-file's authority did not sign")


def test_shoot_takes_the_certificates_too(
    scheduler: str, certificates: Certificates, tmp_path: Path
) -> None:
    roll = tmp_path / "roll"
    base = ["shoot", SCENE, "--roll", str(roll), "--sim-speed", "1e9", "--scheduler", scheduler]
    result = _portray(*base, *certificates.options("intruder"))
    _refused(result, roll, "refused this client's certificate")


@pytest.mark.parametrize(
    ("scheduler", "options", "says"),
    [
        ("tls://127.0.0.1:9", {"ca_file": "{folder}/nothing.pem", "cert": "{client}"}, "no such"),
        ("tls://127.0.0.1:9", {"ca_file": "{folder}", "cert": "{client}"}, "not a file"),
        ("tls://127.0.0.1:9", {"ca_file": "/dev/zero", "cert": "{client}"}, "not a file"),
        ("tls://127.0.0.1:9", {"ca_file": "{key}", "cert": "{client}"}, "not a certificate"),
        ("tls://127.0.0.1:9", {"ca_file": "{ca}", "cert": "{client}"}, "the key must be in"),
        (
            "tls://127.0.0.1:9",
            {"ca_file": "{ca}", "cert": "{client}", "key": "{folder}/intruder-key.pem"},
            "key values mismatch",
        ),
        ("tls://127.0.0.1:9", {"ca_file": "{ca}"}, "no --tls-cert (this client's certificate)"),
        ("tcp://127.0.0.1:9", {"cert": "{client}"}, "--tls-cert is for a TLS scheduler"),
        ("local:1", {"ca_file": "{ca}", "key": "{key}"}, "--tls-ca-file and --tls-key are for"),
    ],
)
def test_wrong_certificate_files_are_named_before_any_connection(
    certificates: Certificates,
    scheduler: str,
    options: dict[str, str],
    says: str,
) -> None:
    import dask

    cert, key = certificates.pair("client")
    names = {"folder": certificates.folder, "ca": certificates.ca, "client": cert, "key": key}
    files = TlsFiles(**{field: value.format(**names) for field, value in options.items()})
    # Nothing from Dask's configuration: only what the options name.
    unset = {setting: None for _, _, setting in TLS_SETTINGS}
    with dask.config.set(unset), pytest.raises(ClusterError, match=re.escape(says)):
        cluster_security(scheduler, files)


def test_the_right_files_make_a_mutual_tls_security(certificates: Certificates) -> None:
    cert, key = certificates.pair("client")
    security = cluster_security(
        "tls://127.0.0.1:9", TlsFiles(str(certificates.ca), str(cert), str(key))
    )
    assert security.require_encryption
    context = security.get_connection_args("client")["ssl_context"]
    assert context.verify_mode == ssl.CERT_REQUIRED
    # A local cluster makes its own authority and certificate, run by run.
    local = cluster_security("local:2")
    assert local.require_encryption and local.tls_ca_file != cluster_security("local").tls_ca_file

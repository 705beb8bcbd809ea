"""Rendering on a Dask cluster (``dask.distributed``): frames cut into
square work units (tiles), each rendered by a worker with one thread and
put back in place, so that the image is bit-identical to the in-process
render (the core renders every pixel the same whatever part of the image
it is asked for).

Each scene travels once per worker: its compiled description (``.csd``
text, which reads back to the very same scene) is scattered to every
worker, and each worker parses it once and keeps it while it renders that
scene's tiles. A worker that dies loses only the tiles it was rendering;
the scheduler gives them to another worker. Dask is optional: ``pip
install 'portray[cluster]'``.

A ``tls://`` scheduler is reached with mutual TLS, this client's
certificates given as :class:`TlsFiles` or taken from Dask's configuration
(:func:`cluster_security`); ``local:N`` clusters use TLS with a
certificate made for the run, and listen on the loopback address only.

Examples
--------
>>> with Cluster("local:2") as cluster:  # doctest: +SKIP
...     [result] = cluster.render([(compiled, RenderSettings())])
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import re
import secrets
import ssl
import stat
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from portray import _core
from portray.errors import PortrayError
from portray.rendering import RenderResult
from portray.settings import RenderSettings

UNIT_SIDES = (512, 256, 128, 64)
"""Sides a work unit may have, in pixels: the largest that still gives
every worker four units to take (so that a slow or lost worker holds up
little) is used. A unit has a fixed cost of about 3 ms (the scheduler, the
world built again, the spectra; bench/distributed_overhead.py), so big
frames want big units: 4096 x 4096 glass8 on two workers took 9.0 s in
128-pixel units and 4.9 s in 512-pixel ones."""
UNITS_PER_WORKER = 4
CONNECT_TIMEOUT = 10.0
_LOCAL = re.compile(r"local(?::(\d+))?")
LOOPBACK = "127.0.0.1"
"""The address every server of a ``local:N`` cluster listens on."""
MAX_LOCAL_WORKERS = 256
"""The most worker processes ``local:N`` starts: each is a Python process
of its own, and more than a few per core only share the cores."""


class ClusterError(PortrayError):
    """The cluster cannot be reached, or went away during the work."""


def parse_scheduler(text: str) -> tuple[str, int]:
    """``("local", workers)`` for ``local`` / ``local:N``, else
    ``(address, 0)`` for a running scheduler (``tls://HOST:PORT``,
    ``tcp://HOST:PORT``, or ``HOST:PORT``, which Dask reads as TCP).

    Every address is checked here, before any work starts, so that a
    mistyped one is a message rather than an error from deep in Dask.

    Examples
    --------
    >>> parse_scheduler("local:3")
    ('local', 3)
    >>> parse_scheduler("tcp://[::1]:8786")
    ('tcp://[::1]:8786', 0)
    >>> parse_scheduler("tls://10.0.0.5:8786")
    ('tls://10.0.0.5:8786', 0)
    >>> parse_scheduler("tcp://host:port")
    Traceback (most recent call last):
    ...
    devices.errors.PortrayError: --scheduler 'tcp://host:port': the port must be a number ...
    """
    match = _LOCAL.fullmatch(text)
    if match:
        workers = int(match.group(1)) if match.group(1) else 0
        if match.group(1) and not 1 <= workers <= MAX_LOCAL_WORKERS:
            raise PortrayError(
                f"--scheduler {text}: local:N needs at least one worker, and at most "
                f"{MAX_LOCAL_WORKERS}"
            )
        return "local", workers
    scheme, separator, rest = text.partition("://")
    if not separator:
        scheme, rest = "tcp", text
    if scheme not in ("tls", "tcp"):
        raise PortrayError(
            f"--scheduler {text!r}: portray reaches a Dask scheduler over tls:// "
            "(tls://HOST:8786) or tcp://, or starts one here with local[:N]"
        )
    _check_host_port(text, rest)
    return text, 0


def _check_host_port(text: str, rest: str) -> None:
    host, colon, port = rest.rpartition(":")
    if not colon or not host:
        raise PortrayError(
            f"--scheduler {text!r}: expected a scheduler address such as tls://HOST:8786, "
            "or local[:N]"
        )
    if not (port.isascii() and port.isdigit() and 1 <= int(port) <= 65535):
        raise PortrayError(
            f"--scheduler {text!r}: the port must be a number from 1 to 65535, not {port!r}"
        )
    bracketed = host.startswith("[") and host.endswith("]") and len(host) > 2
    if (":" in host or "[" in host) and not bracketed:
        raise PortrayError(
            f"--scheduler {text!r}: an IPv6 host goes in brackets, as in tcp://[::1]:8786"
        )
    if any(character in host for character in "/?#@ ") or not host.isprintable():
        raise PortrayError(f"--scheduler {text!r}: {host!r} is not a host name or address")


def choose_unit(sizes: Sequence[tuple[int, int]], workers: int) -> int:
    """The work unit's side for frames of ``sizes`` on ``workers`` workers."""
    for side in UNIT_SIDES:
        count = sum(len(units_of(width, height, side)) for width, height in sizes)
        if count >= UNITS_PER_WORKER * max(workers, 1):
            return side
    return UNIT_SIDES[-1]


def units_of(width: int, height: int, side: int) -> list[tuple[int, int, int, int]]:
    """The work units covering a ``width`` x ``height`` frame, row by row:
    ``(x, y, width, height)``."""
    return [
        (x, y, min(side, width - x), min(side, height - y))
        for y in range(0, height, side)
        for x in range(0, width, side)
    ]


def _dask() -> Any:
    try:
        import distributed
    except ImportError:
        raise PortrayError(
            "--scheduler needs Dask's distributed scheduler, which is not installed: "
            "pip install 'portray[cluster]' (on this machine and every worker)"
        ) from None
    return distributed


@dataclass(frozen=True)
class TlsFiles:
    """This client's files for a ``tls://`` scheduler, by the names Dask's
    own command-line tools give them: ``ca_file``, the certificate of the
    authority that signed the cluster's certificates (``--tls-ca-file``);
    ``cert`` and ``key``, this client's certificate and private key
    (``--tls-cert``, ``--tls-key``; the key may be in the certificate's
    file instead). Each one not given (``None``) comes from Dask's
    configuration, as :data:`TLS_SETTINGS` names it.

    Examples
    --------
    >>> TlsFiles(ca_file="ca.pem", cert="client.pem").given()
    ('--tls-ca-file', '--tls-cert')
    """

    ca_file: str | None = None
    cert: str | None = None
    key: str | None = None

    def given(self) -> tuple[str, ...]:
        """The options given, by name."""
        return tuple(
            option for field, option, _ in TLS_SETTINGS if getattr(self, field) is not None
        )


TLS_SETTINGS = (
    ("ca_file", "--tls-ca-file", "distributed.comm.tls.ca-file"),
    ("cert", "--tls-cert", "distributed.comm.tls.client.cert"),
    ("key", "--tls-key", "distributed.comm.tls.client.key"),
)
"""Each of :class:`TlsFiles`' fields: its option, and the Dask setting it
otherwise comes from (a config file's key, or the environment variable
``DASK_`` + the key in capitals, ``.`` as ``__`` and ``-`` as ``_``)."""


def environment_variable(setting: str) -> str:
    """The environment variable that sets Dask's ``setting``.

    Examples
    --------
    >>> environment_variable("distributed.comm.tls.ca-file")
    'DASK_DISTRIBUTED__COMM__TLS__CA_FILE'
    """
    return "DASK_" + setting.upper().replace(".", "__").replace("-", "_")


def cluster_security(scheduler: str, tls: TlsFiles | None = None) -> Any:
    """The ``distributed.security.Security`` that portray connects to
    ``scheduler`` with: for ``tls://``, mutual TLS with the files of
    ``tls``, or of Dask's configuration where ``tls`` names none; for
    ``local:N``, a certificate made for this run (it needs the
    ``cryptography`` package); for ``tcp://``, ``None`` (no encryption, as
    Dask's configuration has it).

    Every file is read and loaded here, before any connection, so that a
    missing or wrong one is a message naming its option.

    Raises
    ------
    ClusterError
        ``tls://`` without this client's certificates, a file that cannot
        be read or is not a certificate or key, or TLS options given for
        a ``tcp://`` or ``local:N`` cluster, which would not use them.

    Examples
    --------
    >>> cluster_security("tcp://10.0.0.5:8786") is None
    True
    >>> cluster_security("tcp://10.0.0.5:8786", TlsFiles(cert="client.pem"))
    Traceback (most recent call last):
    ...
    portray.distributed.ClusterError: --scheduler tcp://10.0.0.5:8786: --tls-cert is for a TLS ...
    >>> cluster_security("tls://10.0.0.5:8786", TlsFiles("no/such/ca.pem", "client.pem"))
    Traceback (most recent call last):
    ...
    portray.distributed.ClusterError: --tls-ca-file 'no/such/ca.pem': no such file
    """
    address, _ = parse_scheduler(scheduler)
    given = tls.given() if tls is not None else ()
    if address == "local":
        if given:
            raise ClusterError(
                f"--scheduler {scheduler}: {_are(given)} for a tls:// scheduler; local:N "
                "secures its workers with a certificate made for the run"
            )
        return _temporary_security()
    if not address.startswith("tls://"):
        if given:
            raise ClusterError(
                f"--scheduler {scheduler}: {_are(given)} for a TLS scheduler (tls://HOST:PORT); "
                "a tcp:// one is not encrypted, and anyone who reaches it runs code on its "
                "workers (docs/distributed.md, 'Securing a cluster')"
            )
        return None
    import dask

    files = tls or TlsFiles()
    chosen: dict[str, tuple[str, str]] = {}  # field: (value, where it came from)
    for field, option, setting in TLS_SETTINGS:
        value = getattr(files, field)
        if value is not None:
            chosen[field] = (str(value), option)
        elif dask.config.get(setting, None):
            chosen[field] = (str(dask.config.get(setting)), f"Dask's {setting}")
    # A file named but unreadable first: it may be the one meant as missing.
    for value, source in chosen.values():
        _check_readable(value, source)
    missing = [option for field, option, _ in TLS_SETTINGS[:2] if field not in chosen]
    if missing:
        raise ClusterError(f"--scheduler {scheduler}: {_no_certificate(missing)}")
    _check_loads(chosen)
    ca_file, cert = chosen["ca_file"][0], chosen["cert"][0]
    key = chosen["key"][0] if "key" in chosen else None
    return _dask().Security(
        tls_ca_file=ca_file, tls_client_cert=cert, tls_client_key=key, require_encryption=True
    )


def _are(options: Sequence[str]) -> str:
    if len(options) == 1:
        return f"{options[0]} is"
    return f"{', '.join(options[:-1])} and {options[-1]} are"


def _no_certificate(missing: list[str]) -> str:
    what = {
        "--tls-ca-file": "--tls-ca-file (the authority that signed the cluster's certificates)",
        "--tls-cert": "--tls-cert (this client's certificate)",
    }
    variables = ", ".join(environment_variable(setting) for _, _, setting in TLS_SETTINGS)
    return (
        "a TLS scheduler admits clients with a certificate from the cluster's authority, and "
        f"this one has no {' and no '.join(what[option] for option in missing)}: give "
        "--tls-ca-file CA.pem --tls-cert CLIENT.pem --tls-key CLIENT-KEY.pem, or set Dask's "
        "distributed.comm.tls.ca-file, .client.cert and .client.key (in a Dask config file, "
        f"or as {variables})"
    )


def _check_readable(value: str, source: str) -> None:
    # Dask takes a value with a line break as the PEM text itself.
    if "\n" in value:
        return
    try:
        mode = os.stat(value).st_mode
        if not stat.S_ISREG(mode):
            # Not a folder, and not a device that reads on without end.
            raise ClusterError(f"{source} {value!r}: not a file")
        with open(value, "rb") as file:
            file.read(1)
    except FileNotFoundError:
        raise ClusterError(f"{source} {value!r}: no such file") from None
    except (OSError, ValueError) as error:
        reason = error.strerror if isinstance(error, OSError) and error.strerror else error
        raise ClusterError(f"{source} {value!r}: cannot read it ({reason})") from None


def _check_loads(chosen: dict[str, tuple[str, str]]) -> None:
    """Loads the files as Dask will, naming the one that fails."""
    (ca_file, ca_source), (cert, cert_source) = chosen["ca_file"], chosen["cert"]
    try:
        if "\n" in ca_file:
            context = ssl.create_default_context(ssl.Purpose.SERVER_AUTH, cadata=ca_file)
        else:
            context = ssl.create_default_context(ssl.Purpose.SERVER_AUTH, cafile=ca_file)
    except (ssl.SSLError, ValueError) as error:
        raise ClusterError(
            f"{ca_source} {_shown(ca_file)}: not a certificate in PEM form ({error})"
        ) from None
    key, key_source = chosen.get("key", (None, ""))
    pair = f"{cert_source} {_shown(cert)}" + (f" with {key_source} {_shown(key)}" if key else "")
    with tempfile.TemporaryDirectory() as folder:
        key_file = None if key is None else _as_file(key, folder, "key")
        try:
            context.load_cert_chain(_as_file(cert, folder, "cert"), key_file)
        except (ssl.SSLError, ValueError) as error:
            advice = "" if key else " (without --tls-key, the key must be in the same file)"
            raise ClusterError(
                f"{pair}: not a certificate and its private key in PEM form{advice}: {error}"
            ) from None


def _as_file(value: str, folder: str, name: str) -> str:
    """``value``, a file's name or PEM text (which ``ssl`` loads only from a
    file: written into ``folder``)."""
    if "\n" not in value:
        return value
    path = os.path.join(folder, f"{name}.pem")
    with open(path, "w") as file:
        file.write(value)
    return path


def _shown(value: str) -> str:
    return "(PEM text)" if "\n" in value else repr(value)


def _temporary_security() -> Any:
    try:
        return _dask().Security.temporary()
    except ImportError:
        raise ClusterError(
            "--scheduler local:N secures its workers with a certificate made for the run, "
            "which needs the cryptography package: pip install 'portray[cluster]'"
        ) from None


@dataclass(frozen=True)
class _Scene:
    """What a worker needs to rebuild a scene: its ``.csd`` text, the folder
    its relative names are read from, and a key for the worker's cache."""

    key: str
    csd: str
    directory: str


# A worker's parsed scenes, by key: parsed once, reused for every unit.
_WORKER_SCENES: dict[str, _core.CompiledScene] = {}
_WORKER_SCENES_KEPT = 4


def _render_unit(scene: _Scene, settings: RenderSettings) -> tuple[np.ndarray, dict[str, int]]:
    """Runs on a worker: one unit of one frame."""
    from portray.rendering import render_compiled

    compiled = _WORKER_SCENES.get(scene.key)
    if compiled is None:
        compiled = _core.read_csd_text(scene.csd, f"{scene.key[:12]}.csd", scene.directory)
        while len(_WORKER_SCENES) >= _WORKER_SCENES_KEPT:
            _WORKER_SCENES.pop(next(iter(_WORKER_SCENES)))
        _WORKER_SCENES[scene.key] = compiled
    result = render_compiled(compiled, settings)
    return result.xyz, result.counters


def _worker_version() -> str:
    import portray

    return portray.__version__


class Cluster:
    """A connection to a Dask cluster (``tls://HOST:PORT``, with this
    client's certificates from ``tls`` or Dask's configuration; or
    ``tcp://HOST:PORT``), or a ``LocalCluster`` of worker processes started
    here (``local[:N]``; N defaults to one per core), secured by TLS with a
    certificate made for the run and listening on 127.0.0.1 only (the
    scheduler, the workers, their nannies and the dashboard). A context
    manager; closing it stops a local cluster.

    Everything is checked before the first connection (the address, the
    certificate files: :func:`cluster_security`); a scheduler that refuses
    this client's certificate, or whose certificate this client's
    authority did not sign, is a :class:`ClusterError`."""

    def __init__(
        self, scheduler: str, timeout: float | None = None, *, tls: TlsFiles | None = None
    ) -> None:
        distributed = _dask()
        timeout = timeout if timeout is not None else _connect_timeout()
        address, workers = parse_scheduler(scheduler)
        security = cluster_security(scheduler, tls)
        # Quiet: Dask logs a lost worker or connection as it recovers, which
        # is not portray's output; what cannot be recovered is reported.
        for name in list(logging.root.manager.loggerDict):
            if name.split(".")[0] in ("distributed", "tornado", "asyncio"):
                logging.getLogger(name).setLevel(logging.CRITICAL)
        for name in ("distributed", "tornado", "asyncio"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        self.scheduler = scheduler
        self._local: Any = None
        try:
            if address == "local":
                # Loopback keeps out other machines; TLS, also other users of
                # this one (any of them can reach a loopback port).
                self._local = distributed.LocalCluster(
                    n_workers=workers or os.cpu_count() or 1,
                    threads_per_worker=1,
                    processes=True,
                    host=LOOPBACK,
                    protocol="tls://",
                    security=security,
                    scheduler_port=0,
                    dashboard_address=f"{LOOPBACK}:0",
                    silence_logs=logging.ERROR,
                )
                self.client = distributed.Client(self._local, timeout=timeout)
            else:
                self.client = distributed.Client(address, timeout=timeout, security=security)
        except (OSError, TimeoutError, ValueError) as error:
            self.close()
            if isinstance(error, ValueError) and "SSL" not in str(error):
                raise
            refusal = _tls_refusal(error, address.startswith("tls://"))
            if refusal is not None:
                raise ClusterError(f"the Dask scheduler at {scheduler} {refusal}") from None
            raise ClusterError(
                f"cannot reach the Dask scheduler at {scheduler}: {error} (is "
                "`dask scheduler` running there, and the port open?)"
            ) from None
        self._check_workers()

    def _check_workers(self) -> None:
        import portray

        try:
            versions = self.client.run(_worker_version)
        except Exception as error:  # a worker without portray cannot unpickle the call
            raise ClusterError(
                f"a worker of {self.scheduler} cannot run portray ({type(error).__name__}: "
                f"{error}): install portray {portray.__version__} on every worker"
            ) from None
        wrong = {w: v for w, v in versions.items() if v != portray.__version__}
        if wrong:
            listed = ", ".join(f"{w} has {v}" for w, v in sorted(wrong.items()))
            raise ClusterError(
                f"every worker needs portray {portray.__version__} (bit-identical images): "
                + listed
            )

    @property
    def dashboard_link(self) -> str | None:
        """The Dask dashboard's address, when the scheduler serves one."""
        try:
            services = self.client.scheduler_info().get("services", {})
        except Exception:
            return None
        # Without bokeh a scheduler lists the service but serves no pages.
        serves = "dashboard" in services and (self._local is None or _has_dashboard())
        return str(self.client.dashboard_link) if serves else None

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))

    def describe(self) -> str:
        """One line for the user, as Dask users expect to see it: the
        scheduler's address, its workers and their threads, the dashboard.

        Examples
        --------
        >>> with Cluster("local:2") as cluster:  # doctest: +SKIP
        ...     print(cluster.describe())
        Dask scheduler tls://127.0.0.1:40113 (local): 2 workers, 2 threads; dashboard ...
        """
        try:
            info = self.client.scheduler_info()
        except Exception:
            info = {}
        workers = info.get("workers", {})
        threads = sum(int(worker.get("nthreads", 0)) for worker in workers.values())
        address = info.get("address") or self.scheduler
        where = f"{address} (local)" if self._local is not None else str(address)
        link = self.dashboard_link
        dashboard = f"dashboard {link}" if link else "no dashboard (pip install bokeh for one)"
        return (
            f"Dask scheduler {where}: {_count(len(workers), 'worker')}, "
            f"{_count(threads, 'thread')}; {dashboard}"
        )

    def close(self) -> None:
        client = getattr(self, "client", None)
        if client is not None:
            # A scheduler already gone leaves nothing to close.
            with contextlib.suppress(Exception):
                client.close(timeout=5)
        if self._local is not None:
            self._local.close()
            self._local = None

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def render(
        self,
        frames: Sequence[tuple[_core.CompiledScene, RenderSettings]],
        progress: Callable[[int, int], object] | None = None,
        unit: int | None = None,
    ) -> list[RenderResult]:
        """Renders every frame; one progress count over all their units
        (of side ``unit``, or chosen by :func:`choose_unit`). Results come
        in the frames' order, each as the in-process render would give it
        (``seconds`` is the wall time of the whole job)."""
        distributed = _dask()
        started = time.perf_counter()
        # The plan's whole-scene decisions, made once here for every unit.
        from portray.plan import planned_settings

        frames = [(compiled, planned_settings(compiled, s)) for compiled, s in frames]
        if unit is None:
            unit = choose_unit([(s.width, s.height) for _, s in frames], self.workers)
        job = secrets.token_hex(6)
        work: dict[Any, tuple[int, tuple[int, int, int, int]]] = {}
        total = sum(len(units_of(s.width, s.height, unit)) for _, s in frames)
        images = [
            np.zeros((settings.height, settings.width, 3), dtype=np.float32)
            for _, settings in frames
        ]
        counters: list[dict[str, int]] = [{} for _ in frames]
        done = 0
        try:
            # Inside the handling: a worker lost just before is still on
            # the scheduler's list, and sending it the scene fails.
            # Each distinct scene once, to every worker.
            scenes: dict[str, Any] = {}
            keys = [self._scattered(compiled, scenes)[0] for compiled, _ in frames]
            # Every unit of every frame, one thread each.
            for index, ((_, settings), key) in enumerate(zip(frames, keys, strict=True)):
                for region in units_of(settings.width, settings.height, unit):
                    future = self._submit(scenes[key], key, settings, job, index, region)
                    work[future] = (index, region)
            for future in distributed.as_completed(list(work)):
                index, (x, y, width, height) = work[future]
                try:
                    xyz, unit_counters = future.result()
                except ValueError as error:
                    raise PortrayError(str(error)) from None
                images[index][y : y + height, x : x + width] = xyz
                for name, value in unit_counters.items():
                    counters[index][name] = counters[index].get(name, 0) + value
                done += 1
                if progress is not None:
                    progress(done, total)
        except PortrayError:
            self.client.cancel(list(work))
            raise
        except Exception as error:
            self.client.cancel(list(work))
            raise self._stopped(done, total, error) from None
        seconds = time.perf_counter() - started
        from portray.spectral import SpectralBands

        return [
            RenderResult(image, SpectralBands(settings.bands).white_xyz, count, settings, seconds)
            for image, count, (_, settings) in zip(images, counters, frames, strict=True)
        ]

    def render_bands(
        self,
        compiled: _core.CompiledScene,
        settings: RenderSettings,
        progress: Callable[[int, int], object] | None = None,
        unit: int | None = None,
    ) -> ClusterBands:
        """One frame, given in bands of rows from the top as its units come
        back (:class:`ClusterBands`), for a picture written as it renders."""
        return ClusterBands(self, compiled, settings, progress, unit)

    def _scattered(self, compiled: _core.CompiledScene, scenes: dict[str, Any]) -> tuple[str, Any]:
        """The scene's key and its data, sent to every worker the first
        time (``scenes`` holds those sent)."""
        csd = compiled.to_csd()
        key = hashlib.sha256(csd.encode()).hexdigest()
        if key not in scenes:
            scene = _Scene(key, csd, ".")
            # Tried again as a unit is (retries=2): a worker lost just
            # before can still be on the scheduler's list for a moment,
            # and Dask then fails the call (KeyError).
            for attempt in range(1, SCATTER_TRIES + 1):
                try:
                    # Bounded, so that a scatter that never completes (seen
                    # once with a worker just lost) is tried again rather
                    # than waited on for ever: a minute, and a second a MB.
                    timeout = SCATTER_TIMEOUT + len(csd) / 1e6
                    scenes[key] = self.client.scatter(
                        scene, broadcast=True, hash=False, timeout=timeout
                    )
                    break
                except Exception:
                    if attempt == SCATTER_TRIES:
                        raise
                    time.sleep(SCATTER_PAUSE * attempt)
        return key, scenes[key]

    def _submit(
        self,
        scene: Any,
        key: str,
        settings: RenderSettings,
        job: str,
        index: int,
        region: tuple[int, int, int, int],
    ) -> Any:
        """The future of one unit of frame ``index`` of job ``job`` (one
        call of :meth:`render`, or one :class:`ClusterBands`), on one thread."""
        return self.client.submit(
            _render_unit,
            scene,
            replace(settings, region=region, threads=1),
            # Unique to the job (drawn for it): a key still known to the
            # scheduler from an earlier job, or another client's, would
            # give that job's result.
            key=f"portray-unit-{job}-{index}-{region[0]}-{region[1]}-{key[:16]}",
            retries=2,
            pure=False,
        )

    def _stopped(self, done: int, total: int, error: Exception) -> ClusterError:
        return ClusterError(
            f"the render on {self.scheduler} stopped after {done} of {total} units: "
            f"{type(error).__name__}: {error}"
        )


SCATTER_TRIES = 3
"""Tries of sending a scene to every worker, as many as a unit gets."""
SCATTER_PAUSE = 0.5
SCATTER_TIMEOUT = 60.0  # seconds, before the scene's size is added
"""Seconds before the second try, twice that before the third: time for
the scheduler to drop a worker just lost."""

STREAM_WINDOW_UNITS = 2
"""Units per worker a streamed frame keeps in hand beyond the next band
it writes: enough that no worker waits, few enough that the bands held
out of order stay a handful however big the frame."""


class ClusterBands:
    """A frame rendered on a cluster and given in bands of rows from the
    top (iterate: ``(rows, width, 3)`` float32 XYZ), each as soon as its
    units are back and the bands above it are given: a unit that comes
    early is held only until the gap before it closes. Units are submitted
    as the bands ahead are written, at most a few per worker beyond the
    next band (:data:`STREAM_WINDOW_UNITS`), so neither this client nor a
    worker ever holds the whole frame. The pixels are the in-process
    render's (:class:`portray.rendering.BandedRender`).

    The units are strips as wide as the frame, of about
    :data:`portray.rendering.BAND_PIXELS` pixels (fewer rows when that
    would leave a worker fewer than :data:`UNITS_PER_WORKER`), or with
    ``unit``, squares of that side, a band being a row of them. After the
    last band, :attr:`counters` holds the work of every unit and
    :attr:`seconds` the wall time of the job."""

    def __init__(
        self,
        cluster: Cluster,
        compiled: _core.CompiledScene,
        settings: RenderSettings,
        progress: Callable[[int, int], object] | None,
        unit: int | None,
    ) -> None:
        from portray.plan import planned_settings
        from portray.rendering import band_rows, bands_of
        from portray.spectral import SpectralBands

        self._cluster = cluster
        self._compiled = compiled
        self.settings = planned_settings(compiled, settings)
        self.white: np.ndarray = SpectralBands(self.settings.bands).white_xyz
        self.width, self.height = self.settings.width, self.settings.height
        self.counters: dict[str, int] = {}
        self.seconds = 0.0
        self._progress = progress
        workers = max(cluster.workers, 1)
        self._window = STREAM_WINDOW_UNITS * workers
        whole = (0, 0, self.width, self.height)
        if unit is not None:
            rows = unit
            self.bands = [
                [(x, y, min(unit, self.width - x), height) for x in range(0, self.width, unit)]
                for _, y, _, height in bands_of(whole, rows)
            ]
        else:
            rows = band_rows(self.width, self.settings.tile_size)
            while rows > 1 and -(-self.height // rows) < UNITS_PER_WORKER * workers:
                rows //= 2
            self.bands = [[band] for band in bands_of(whole, rows)]

    def __iter__(self) -> Iterator[np.ndarray]:
        distributed = _dask()
        cluster, started = self._cluster, time.perf_counter()
        key, scene = "", None  # the scene is sent inside the handling below
        job = secrets.token_hex(6)
        total = sum(len(units) for units in self.bands)
        pending = distributed.as_completed()
        work: dict[Any, tuple[int, tuple[int, int, int, int]]] = {}
        # Bands being put together: their image and how many units are out.
        held: dict[int, tuple[np.ndarray, list[int]]] = {}
        submitted = given = done = 0

        def submit_ahead() -> None:
            nonlocal submitted
            # Every unit of the next band, and more while the window allows.
            while submitted < len(self.bands) and (
                submitted <= given or len(work) + len(self.bands[submitted]) <= self._window
            ):
                for region in self.bands[submitted]:
                    future = cluster._submit(scene, key, self.settings, job, 0, region)
                    work[future] = (submitted, region)
                    pending.add(future)
                submitted += 1

        try:
            # Inside the handling: a worker lost just before is still on
            # the scheduler's list, and sending it the scene fails.
            key, scene = cluster._scattered(self._compiled, {})
            submit_ahead()
            for future in pending:
                index, (x, _, width, height) = work.pop(future)
                try:
                    xyz, unit_counters = future.result()
                except ValueError as error:
                    raise PortrayError(str(error)) from None
                del future
                units = self.bands[index]
                if len(units) == 1:
                    held[index] = (xyz, [0])
                else:
                    if index not in held:
                        held[index] = (np.empty((height, self.width, 3), np.float32), [len(units)])
                    image, left = held[index]
                    image[:, x : x + width] = xyz
                    left[0] -= 1
                for name, value in unit_counters.items():
                    self.counters[name] = self.counters.get(name, 0) + value
                done += 1
                if self._progress is not None:
                    self._progress(done, total)
                while given in held and held[given][1][0] == 0:
                    band, _ = held.pop(given)
                    given += 1
                    submit_ahead()
                    yield band
                submit_ahead()
        except PortrayError:
            raise
        except Exception as error:
            raise cluster._stopped(done, total, error) from None
        finally:
            # Stopped early (an error, or a writer that failed): no unit
            # is left to run for nothing.
            if work:
                cluster.client.cancel(list(work))
        self.seconds = time.perf_counter() - started


def _tls_refusal(error: BaseException, tls: bool) -> str | None:
    """What a failed TLS handshake, or a TLS client and a TCP scheduler
    (or the reverse), means, said for the user; ``None`` for any other
    error. Dask says "TLS certificate does not match" when this client
    refused the scheduler's certificate, and passes on the scheduler's
    alert when it refused this client's."""
    text = str(error)
    if not tls:
        if "ConnectionResetError" not in text:
            return None
        return (
            "reset the connection, as a TLS scheduler resets a tcp:// client: if it is one, "
            "give its tls:// address"
        )
    if "certificate does not match" in text or "CERTIFICATE_VERIFY_FAILED" in text:
        return (
            "has a certificate that --tls-ca-file's authority did not sign: --tls-ca-file "
            "must be the certificate of the authority that signed the cluster's"
        )
    # With TLS 1.3 the scheduler judges the client's certificate after the
    # handshake: its refusal reaches the client as an alert, or as the end
    # of the connection when that came first.
    alert = re.search(r"\[SSL: (\w+)\] ([^(]+)", text)
    if alert is not None or "SSLEOFError" in text:
        reason = alert.group(2).strip() if alert is not None else "it closed the connection"
        return (
            f"refused this client's certificate ({reason}): --tls-cert must be signed by the "
            "authority that signed the cluster's certificates"
        )
    if isinstance(error, ValueError):  # Tornado's "cannot convert to SSL"
        return (
            "does not speak TLS (it spoke first, as a tcp:// scheduler does): give its "
            "tcp:// address, or start it with `dask scheduler --protocol tls`"
        )
    return None


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}" + ("" if number == 1 else "s")


def _connect_timeout() -> float:
    """Dask's own setting when the user gave one
    (``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT``), else 10 s: Dask's 30 s
    default is long to wait for a scheduler that is not there."""
    if "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT" not in os.environ:
        return CONNECT_TIMEOUT
    import dask
    from dask.utils import parse_timedelta

    seconds = parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"), "s")
    return float(seconds) if seconds is not None else CONNECT_TIMEOUT


def _has_dashboard() -> bool:
    from importlib.util import find_spec

    return find_spec("bokeh") is not None

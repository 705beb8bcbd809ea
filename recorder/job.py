"""The shoot job: scenes rendered and photographed onto film, one slide
per frame, or a sequence of frames onto motion-picture film on an
animation camera back, into a roll folder (``portray shoot`` calls
:func:`shoot`; docs/shoot.md)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from portray.errors import PortrayError

if TYPE_CHECKING:
    from devices.matrix3000.protocol import CameraBack
    from portray.distributed import TlsFiles
    from recorder.films import FilmType
    from recorder.journal import Journal

Progress = Callable[[str, int, int], None]
"""``(stage, done, total)``: how far a stage of the job (its label, e.g.
``"exposing 2 frame(s)"``) has come."""


def shoot(
    scenes: Sequence[str | os.PathLike[str]],
    roll: str | os.PathLike[str],
    *,
    frames: int = 1,
    framebuffer: str = "comtal",
    profile: str | os.PathLike[str] | None = None,
    resume: bool = False,
    sim_speed: float = 1.0,
    scheduler: str | None = None,
    tls: TlsFiles | None = None,
    port: str | None = None,
    framebuffer_port: str | None = None,
    framebuffer_usb: str | None = None,
    camera_back: str = "still",
    magazine: int | None = None,
    sequence: tuple[int, int] | None = None,
    on_progress: Progress | None = None,
    on_scheduler: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Renders ``scenes`` and shoots each onto ``frames`` frames of film in
    the roll folder ``roll``; returns the roll's summary, what it writes
    to ``roll.json``: which frame holds each picture (picture ``i`` is
    scene ``i // frames``) and the frames spoiled on the way.

    Every scene is rendered at the frame buffer's 512 x 512 (a ``.scn``
    compiled first when its ``.csd`` is stale) before anything is
    exposed, and mapped to the recorder's code values by ``profile`` (a
    profile name or file; by default the film's: ``film-recorder`` for
    Kodachrome 25, ``film-recorder-vision3`` for the camera backs' VISION3). A journal in the
    roll folder records every step, so that a shoot cut short (a device
    fault, Ctrl-C) is finished with ``resume=True`` and the same
    ``scenes``, exposing nothing twice; a resumed shoot keeps the frames,
    frame buffer, profile, camera back, magazine and sequence it began
    with.

    With ``sequence``, the one scene's frames ``first`` to ``last`` are
    the pictures, one film frame each (:func:`recorder.sequence.frame_picture`),
    rendered as they are shot, or ahead of the exposures on a cluster.

    Parameters
    ----------
    scenes
        Scene descriptions (``.scn``) or compiled scenes (``.csd``).
    roll
        The roll folder: new, or for ``resume`` the one the shoot began in.
    frames
        Slides of each scene.
    framebuffer
        ``"comtal"`` or ``"fb8"``, the frame buffer the recorder photographs.
    profile
        The recorder's display profile.
    resume
        Finish the shoot in ``roll``.
    sim_speed
        The simulated recorder's clock, in times real time.
    scheduler
        Render on a Dask cluster: ``tls://HOST:8786`` (or ``tcp://``,
        unencrypted), or ``local[:N]`` for N worker processes here.
    tls
        This client's certificate files for a ``tls://`` scheduler
        (:class:`portray.distributed.TlsFiles`); by default Dask's
        configuration (``distributed.comm.tls.*``).
    port, framebuffer_port, framebuffer_usb
        A real recorder's serial port, and a real 8-bit frame buffer's
        port or a Comtal's USB ids (``VID:PID``). Without ``port`` the
        simulated recorder shoots and the developed slides are written to
        the roll folder (``frame-NNN.exr``, ``.png``, ``contact-sheet.png``).
    camera_back
        The recorder's camera back: ``"still"`` (35 mm slides), or the
        animation backs ``"16mm"`` and ``"35mm"`` (motion-picture film).
    magazine
        An animation back's magazine, in feet: 100 (the default) or 400.
    sequence
        ``(first, last)``: shoot frames ``first`` to ``last`` of the one
        scene, each on its own frame of film.
    on_progress
        Called with ``(stage, done, total)`` as the renders and the
        exposures go on; nothing is printed.
    on_scheduler
        Called with one line naming the cluster, its workers and its
        dashboard once the renders' cluster is connected.

    Raises
    ------
    portray.errors.PortrayError
        With one message and one next step: the inputs or devices refused
        before any work, the roll or magazine too short, a device fault
        (``resume`` finishes the roll), a journal that cannot be trusted.
    recorder.roll_folder.ShootInterrupted
        Ctrl-C after the shoot began (a ``KeyboardInterrupt``).

    Examples
    --------
    One frame of a scene on the simulated recorder, its clock run fast:

    >>> import json, tempfile
    >>> from pathlib import Path
    >>> import recorder
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     scene = Path(folder, "ball.scn")
    ...     _ = scene.write_text(
    ...         "Camera at (0, 0, 1000)\\nTarget at (0, 0, 0)\\n"
    ...         "Light point intensity 1e6 white at (0, 1000, 1000)\\n"
    ...         "Object is red sphere at (0, 0, 0) scale (200, 200, 200)\\n"
    ...     )
    ...     roll = Path(folder, "roll")
    ...     summary = recorder.shoot([scene], roll, sim_speed=1e9)
    ...     saved = json.loads((roll / "roll.json").read_text())
    ...     slide = (roll / "frame-001.png").exists()
    >>> summary, summary == saved, slide
    ({'pictures': {'0': 1}, 'spoiled': []}, True, True)
    """
    import json

    from portray.atomic import write_text_atomically
    from recorder.roll_folder import RigChoice, open_roll

    if isinstance(scenes, (str, os.PathLike)):
        raise TypeError("scenes: a list of scene files, not one name")
    named = [Path(scene) for scene in scenes]
    if not named:
        raise PortrayError("no scenes to shoot")
    if frames < 1:
        raise PortrayError(f"--frames {frames}: shoot each scene on 1 frame or more")
    journal = open_roll(roll, resume)
    folder = Path(roll)
    header = journal.header()
    profile_name = None if profile is None else os.fspath(profile)
    if header is not None:
        # Journals before several scenes per roll name one "scene".
        shot = header.get("scenes") or [header.get("scene")]
        if shot != [str(scene) for scene in named]:
            raise PortrayError(
                f"{folder}: this roll holds a shoot of {', '.join(map(str, shot))}, not "
                + ", ".join(map(str, named))
            )
        # A resumed shoot is the one that began.
        framebuffer = header.get("framebuffer", framebuffer)
        profile_name = header.get("profile") or profile_name
        camera_back = header.get("camera_back", "still")
        magazine = header.get("magazine")
        kept = header.get("sequence")
        sequence = (kept[0], kept[1]) if kept else None
        frames = 1 if sequence else header["pictures"] // len(named)
    back = _camera_back(camera_back, magazine)
    if back.animation and magazine is None:
        magazine = back.magazines[0]
    if sequence is not None:
        _check_sequence(sequence, named, frames)
    rig = RigChoice(framebuffer, port, framebuffer_port, framebuffer_usb, sim_speed, back.name)
    rig.check()
    film = _film(header, back)
    description: dict[str, Any] = {
        "scenes": [str(scene) for scene in named],
        "framebuffer": framebuffer,
        "profile": profile_name,
    }
    if back.animation:
        description |= {"camera_back": back.name, "magazine": magazine}
    if sequence is not None:
        description["sequence"] = list(sequence)
    shot_on = _ShotOn(folder, journal, film, back, magazine, rig, description)
    if sequence is None:
        # Before the renders: pictures that the roll cannot hold.
        _check_roll_length(journal, film, named, frames, back, magazine)
        _shoot_scenes(
            shot_on, named, frames, profile_name, scheduler, tls, on_progress, on_scheduler
        )
    else:
        _check_magazine(journal, film, sequence, back, magazine)
        _shoot_sequence(
            shot_on, named[0], sequence, profile_name, scheduler, tls, on_progress, on_scheduler
        )
    summary = journal.summary()
    write_text_atomically(folder / "roll.json", json.dumps(summary, indent=1) + "\n")
    return summary


class _ShotOn:
    """Where and on what a shoot's pictures go: the roll folder and its
    journal, the film, the camera back and magazine, the rig, and the
    journal's description of the shoot."""

    def __init__(
        self,
        folder: Path,
        journal: Journal,
        film: FilmType,
        back: CameraBack,
        magazine: int | None,
        rig: Any,
        description: dict[str, Any],
    ) -> None:
        self.folder, self.journal, self.film = folder, journal, film
        self.back, self.magazine, self.rig = back, magazine, rig
        self.description = description


def _shoot_scenes(
    shot_on: _ShotOn,
    named: list[Path],
    frames: int,
    profile_name: str | None,
    scheduler: str | None,
    tls: TlsFiles | None,
    on_progress: Progress | None,
    on_scheduler: Callable[[str], None] | None,
) -> None:
    """Every scene rendered first, then each shot on ``frames`` frames."""
    import numpy as np

    from portray.display import load_profile, xyz_to_device_codes
    from recorder.roll_folder import shoot_pictures

    pictures = len(named) * frames
    device = load_profile(profile_name or shot_on.film.profile)
    results = _render_all(named, scheduler, tls, on_progress, on_scheduler)
    # Frame buffers hold 8 bits per channel, whatever the profile's depth;
    # one picture per scene, shown on each of its frames.
    codes = np.stack(
        [xyz_to_device_codes(result.xyz, device, result.white, bits=8) for result in results]
    )
    stage = f"exposing {pictures} frame(s)"
    shoot_pictures(
        shot_on.folder,
        shot_on.journal,
        codes,
        pictures,
        shot_on.film,
        shot_on.rig,
        description=shot_on.description,
        missing=lambda missing: _scenes_of(missing, named, pictures),
        on_exposure=None if on_progress is None else _stage(on_progress, stage),
        magazine=shot_on.magazine,
    )


def _shoot_sequence(
    shot_on: _ShotOn,
    scene: Path,
    sequence: tuple[int, int],
    profile_name: str | None,
    scheduler: str | None,
    tls: TlsFiles | None,
    on_progress: Progress | None,
    on_scheduler: Callable[[str], None] | None,
) -> None:
    """The sequence's frames, each rendered as the shoot comes to it (on
    a cluster: ahead of it) and shot on its own frame of film."""
    import contextlib

    from portray.compiler import compiled_scene
    from portray.display import load_profile, xyz_to_device_codes
    from portray.rendering import RenderResult, RenderSettings
    from recorder.roll_folder import shoot_pictures
    from recorder.sequence import RenderStopped, SequencePictures, frame_ranges

    first, last = sequence
    pictures = last - first + 1
    device = load_profile(profile_name or shot_on.film.profile)
    compiled = compiled_scene(scene)

    def codes(result: RenderResult) -> Any:
        return xyz_to_device_codes(result.xyz, device, result.white, bits=8)

    def missing(numbers: list[int]) -> str:
        frames = frame_ranges([first + number for number in numbers])
        return f"frames {frames} of {scene} (--sequence for each range)"

    stage = f"exposing {pictures} frame(s)"
    with contextlib.ExitStack() as stack:
        cluster = None
        if scheduler is not None:
            from portray.distributed import Cluster

            cluster = stack.enter_context(Cluster(scheduler, tls=tls))
            if on_scheduler is not None:
                on_scheduler(cluster.describe())
        settings = RenderSettings(width=512, height=512)
        source = stack.enter_context(
            SequencePictures(compiled, first, pictures, settings, codes, cluster)
        )
        try:
            shoot_pictures(
                shot_on.folder,
                shot_on.journal,
                source,
                pictures,
                shot_on.film,
                shot_on.rig,
                description=shot_on.description,
                missing=missing,
                on_exposure=None if on_progress is None else _stage(on_progress, stage),
                magazine=shot_on.magazine,
            )
        except RenderStopped as error:
            raise PortrayError(
                f"{error}; put that right and run the same command again with --resume (the "
                f"journal {shot_on.journal.path} keeps what was done)"
            ) from None


def _camera_back(name: str, magazine: int | None) -> CameraBack:
    """The camera back named, with a magazine it takes."""
    from devices.matrix3000.protocol import camera_back

    try:
        back = camera_back(name)
    except ValueError as error:
        raise PortrayError(f"--camera-back: {error}") from None
    if magazine is not None and not back.animation:
        raise PortrayError(
            "--magazine goes with an animation back: add --camera-back 16mm or --camera-back 35mm"
        )
    if magazine is not None and magazine not in back.magazines:
        lengths = " or ".join(f"{feet}ft" for feet in back.magazines)
        raise PortrayError(f"--magazine {magazine}ft: the {back.description} takes {lengths}")
    return back


def _film(header: dict[str, Any] | None, back: CameraBack) -> FilmType:
    """The film a shoot is on: a resumed one's, or the back's own."""
    from recorder.films import DEFAULT_FILM, film_type

    if header is not None:
        return film_type(header["film"])
    return film_type(back.films[0] if back.animation else DEFAULT_FILM)


def _check_sequence(sequence: tuple[int, int], scenes: list[Path], frames: int) -> None:
    first, last = sequence
    if not 0 <= first <= last:
        raise PortrayError(f"--sequence {first}-{last}: expected FIRST-LAST with FIRST <= LAST")
    if len(scenes) != 1:
        raise PortrayError("--sequence shoots the frames of one scene: give one scene")
    if frames != 1:
        raise PortrayError(
            "--frames repeats a still picture; --sequence gives every frame its own: give one"
        )


def _check_magazine(
    journal: Journal,
    film: FilmType,
    sequence: tuple[int, int],
    back: CameraBack,
    magazine: int | None,
) -> None:
    """Refuses, before anything is rendered or exposed, a sequence that
    does not fit on the film: a new magazine (or roll), or what a resumed
    one has left. Counted, not listed."""
    from recorder.sequence import frame_ranges

    first, last = sequence
    pictures = last - first + 1
    missing = pictures - journal.done_count()
    left = journal.frames_left()
    if back.animation and magazine is not None:
        capacity = back.frames(magazine)
        what = f"a {magazine} ft magazine ({capacity} frames) of {film.name}"
        longer = [feet for feet in back.magazines if back.frames(feet) >= pictures]
        other = f", or load a {longer[0]} ft magazine (--magazine {longer[0]}ft)" if longer else ""
    else:
        capacity, what, other = film.frames, f"a roll ({film.frames} frames) of {film.name}", ""
    if left is None and missing > capacity:
        raise PortrayError(
            f"--sequence {first}-{last}: {pictures} frames do not fit on {what}: shoot at most "
            f"{capacity} frames into this roll folder (--sequence {first}-{first + capacity - 1}) "
            f"and the rest into another{other}"
        )
    if left is not None and missing > left:
        done = journal.done_pictures()
        rest = frame_ranges([first + p for p in range(pictures) if p not in done])
        film_word = "magazine" if back.animation else "roll"
        raise PortrayError(
            f"{journal.path.parent}: the {film_word} has {left} frame(s) left for {missing} "
            f"frame(s) still to shoot: load a new {film_word} and shoot frames {rest} into a "
            "new roll folder"
        )


def _stage(on_progress: Progress, stage: str) -> Callable[[int, int], None]:
    """``on_progress`` for one stage, as a ``(done, total)`` callback."""

    def progress(done: int, total: int) -> None:
        on_progress(stage, done, total)

    return progress


def _render_all(
    scenes: list[Path],
    scheduler: str | None,
    tls: TlsFiles | None,
    on_progress: Progress | None,
    on_scheduler: Callable[[str], None] | None,
) -> list[Any]:
    """Every scene at the frame buffer's 512 x 512, in process or on a Dask
    cluster; nothing is returned unless every render is complete."""
    from portray.compiler import compiled_scene
    from portray.rendering import RenderSettings, render_compiled

    settings = RenderSettings(width=512, height=512)
    compiled = [compiled_scene(scene) for scene in scenes]
    label = f"rendering {scenes[0].name}" + (
        f" and {len(scenes) - 1} more" if len(scenes) > 1 else ""
    )
    progress = _stage(on_progress or (lambda *_: None), label)
    progress(0, len(compiled))
    if scheduler is None:
        results = []
        for number, scene in enumerate(compiled):

            def scene_progress(done: int, total: int, number: int = number) -> None:
                progress(number * total + done, len(compiled) * total)

            results.append(render_compiled(scene, settings, progress=scene_progress))
        return results
    from portray.distributed import Cluster

    with Cluster(scheduler, tls=tls) as cluster:
        if on_scheduler is not None:
            on_scheduler(cluster.describe())
        return cluster.render([(scene, settings) for scene in compiled], progress=progress)


def _check_roll_length(
    journal: Journal,
    film: FilmType,
    scenes: list[Path],
    frames: int,
    back: CameraBack,
    magazine: int | None,
) -> None:
    """Refuses, before anything is rendered, more pictures than the roll
    can hold: a new roll's (or magazine's) length, or what a resumed roll
    has left. Counted without listing the pictures, so that any number of
    frames is answered at once."""
    pictures = len(scenes) * frames
    missing = pictures - journal.done_count()
    left = journal.frames_left()
    capacity = back.frames(magazine) if back.animation and magazine else film.frames
    if left is None and missing > capacity:
        holds = f"a {magazine} ft magazine of " if back.animation else ""
        raise PortrayError(
            f"{pictures} pictures ({len(scenes)} scene(s) x --frames {frames}) do not fit on "
            f"one roll: {holds}{film.name} has {capacity} frames; shoot at most {capacity} "
            "pictures into this roll folder and the rest into another"
        )
    if left is not None and missing > left:
        done = set(journal.done_pictures())
        raise PortrayError(
            f"{journal.path.parent}: the roll has {left} frame(s) left for "
            f"{missing} picture(s) still to shoot: load a new roll of film and shoot "
            f"{_scenes_not_done(done, scenes, frames)} into a new roll folder"
        )


def _scenes_of(missing: list[int], scenes: list[Path], pictures: int) -> str:
    """Which scenes the ``missing`` pictures show, and on how many frames."""
    frames = pictures // len(scenes)
    counts: dict[Path, int] = {}
    for picture in missing:
        scene = scenes[picture // frames]
        counts[scene] = counts.get(scene, 0) + 1
    return ", ".join(f"{scene} (--frames {count})" for scene, count in counts.items())


def _scenes_not_done(done: set[int], scenes: list[Path], frames: int) -> str:
    """As :func:`_scenes_of` for the pictures not ``done``, counted without
    listing them."""
    counts: dict[Path, int] = {}
    for index, scene in enumerate(scenes):
        shot = sum(1 for picture in done if picture // frames == index)
        if frames - shot:
            counts[scene] = counts.get(scene, 0) + frames - shot
    return ", ".join(f"{scene} (--frames {count})" for scene, count in counts.items())

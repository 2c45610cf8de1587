"""`monitor STUDY`: the experimenter's live view of the trial being written, with notes."""

from __future__ import annotations

from pathlib import Path

from .common import number

__all__ = ["register"]


def cmd_monitor(args) -> int:
    study = Path(args.study)
    if not study.is_dir():
        raise ValueError(f"no study folder {args.study!r}")
    if args.note is not None:
        from shiphandling.experiments.follow import StudyFollower
        from shiphandling.experiments.notes import add_note

        follower = StudyFollower(study)
        cur = follower.poll()
        if cur is None:
            raise ValueError(f"no trial to add a note to: {follower.error}")
        note = add_note(cur.folder, args.note, cur.t_s)
        print(f"note at {note['t_s']:.1f} s of {cur.key}: {note['text']}")
        return 0
    from .trials import _display_available, _size

    size = _size(args.size)
    if args.png or not _display_available():
        from shiphandling.ui.monitor import render_png

        if not args.png:
            raise ValueError("no display: give --png FILE to render the monitor's view headless")
        print(f"monitor view: {render_png(study, args.png, size)}")
        return 0
    from shiphandling.ui.monitor import run_monitor

    run_monitor(study, size, args.display, args.fullscreen)
    return 0


def register(sub) -> None:
    m = sub.add_parser(
        "monitor", help="the experimenter's live monitor of a study folder",
        description="Follow the trial being written in STUDY (from this or another machine "
        "that sees the folder): heading error, rudder and helm traces, running score, events, "
        "time left; the trial's analysis and the study so far when it completes. Type a note "
        "and press Enter: it goes to TRIAL.notes.jsonl beside the trial, never into its log. "
        "Esc twice quits.")
    m.add_argument("study", help="study folder")
    m.add_argument("--png", metavar="FILE", help="render the current view to a PNG and exit "
                   "(no window needed)")
    m.add_argument("--note", metavar="TEXT", help="add a note to the current trial and exit")
    m.add_argument("--size", default="1280x800", help="window size WxH (default 1280x800)")
    m.add_argument("--display", type=number(int, minimum=0, maximum=15), default=0,
                   help="monitor index to open on (default 0)")
    m.add_argument("--fullscreen", action="store_true", help="full screen")
    m.set_defaults(func=cmd_monitor)

"""The station built from parts (issue 30 item 3): small modules, a transition table of
bound methods instead of method names, screens that read a StationContext and need no
Station, and screenshots through the station's public API."""
import ast
import os
from pathlib import Path

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"

import pygame  # noqa: E402
from helpers import write_protocol  # noqa: E402

from shiphandling.experiments.lifecycle import TrialLifecycle  # noqa: E402
from shiphandling.experiments.protocol import load_protocol  # noqa: E402
from shiphandling.ui.station import State, StationContext  # noqa: E402
from shiphandling.ui.station.pages import PAGES  # noqa: E402
from shiphandling.ui.station.states import GUARDED  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PARTS = sorted((ROOT / "ui" / "station").glob("*.py"))
MAX_LINES = 260
TRIAL = ('[[block.trial]]\nname = "one"\nship = "A10-10"\nsea = "heavy"\nduration_s = 20.0\n'
         'run_in_s = 2.0\ndevice = "keyboard"\n')


def test_no_station_module_is_over_about_250_lines():
    """ui/station.py was one 860-line object with 59 methods."""
    assert len(PARTS) >= 5
    long = {p.name: n for p in PARTS if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long


def _string_dispatch(tree) -> list[int]:
    """Lines of ``getattr(x, <not a constant>)`` (dispatch by a name computed at run
    time) and of dicts whose values are all method-name strings ("_begin")."""
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id == "getattr" and len(node.args) >= 2 and \
                not isinstance(node.args[1], ast.Constant):
            hits.append(node.lineno)
        if isinstance(node, ast.Dict) and node.values and all(
                isinstance(v, ast.Constant) and isinstance(v.value, str)
                and v.value.startswith("_") for v in node.values):
            hits.append(node.lineno)
    return hits


def test_keys_dispatch_to_bound_methods_not_method_names():
    found = {p.name: _string_dispatch(ast.parse(p.read_text())) for p in PARTS}
    assert not {k: v for k, v in found.items() if v}, found
    # and the scan sees the old forms
    old = ast.parse('KEYS = {1: "_begin", 2: "_ask_quit"}\ngetattr(self, KEYS[k])()\n'
                    'getattr(self, f"_draw_{s}")(x)\n')
    assert len(_string_dispatch(old)) == 3


def test_screenshots_use_only_the_station_s_public_api():
    """ui/screenshots.py drove st._go, st._pause and st._finished."""
    tree = ast.parse((ROOT / "ui" / "screenshots.py").read_text())
    private = sorted({n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)
                      and n.attr.startswith("_") and not n.attr.startswith("__")})
    assert not private, private


class _Sounds:
    no_device = False

    def play(self, name):
        self.last = name


def _context(tmp_path):
    study = load_protocol(write_protocol(tmp_path / "p.toml", TRIAL))
    ctx = StationContext(study, study.station, TrialLifecycle(tmp_path / "study"), _Sounds(),
                         lambda index: None)
    ctx.participant, ctx.specs = "P001", study.trials_for("P001")
    return ctx


def test_a_trial_screen_and_every_page_draw_from_a_context_without_a_station(tmp_path):
    """Screens read a StationContext: a course-keeping screen is built from one (its
    keyboard helm, the study's rate-of-turn scale) and each between-trial page draws
    from one onto a plain surface."""
    from shiphandling.ui.screens import screen_for

    pygame.display.init()
    pygame.font.init()
    ctx = _context(tmp_path)
    view = screen_for(ctx.spec)(ctx, ctx.spec)
    assert view.helm.device == "keyboard"
    assert view.rot_range == ctx.settings.rot_scale_degpm
    ctx.view, ctx.countdown, ctx.last_feedback = view, 2.0, 1.5
    from shiphandling.ui.station.context import FinishedTrial
    ctx.finished = FinishedTrial(ctx.spec, tmp_path, None, "complete")
    surface = pygame.Surface((800, 600))
    drawn = set()
    for state, draw in PAGES.items():
        surface.fill((0, 0, 0))
        draw(surface, ctx, 800, 600, 40, 28, 18)
        assert pygame.transform.average_color(surface)[:3] != (0, 0, 0), state
        drawn.add(state)
    # every between-trial state the station can be in has a page (the form and the
    # questionnaires draw themselves)
    assert set(GUARDED) - {State.FORM, State.QUESTIONNAIRE} <= drawn


def test_no_drawing_function_takes_a_dozen_arguments():
    """draw_plan_view took 14 parameters, six of them the thrusters' state one by one;
    they read the DP session's view now."""
    wide = {}
    for f in sorted((ROOT / "ui").rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.FunctionDef) and node.name.startswith("draw"):
                n = len(node.args.args) + len(node.args.kwonlyargs)
                if n > 11:
                    wide[f"{f.name}:{node.name}"] = n
    assert not wide, wide

"""The station's questionnaire and participant-form screens: sequences of widgets
(ui.widgets) whose answers become the records the life cycle stores
(experiments.questionnaires, experiments.participants).

Every questionnaire and every form item can be skipped, but only explicitly (S, or
ENTER on an empty text), and a skip is recorded as such.
"""

from __future__ import annotations

from shiphandling.experiments.participants import FORM_CHOICES
from shiphandling.experiments.questionnaires import (
    HANDLING_BANDS,
    HANDLING_QUESTIONS,
    TLX_PAIRS,
    TLX_SCALES,
    handling_band,
    tlx_scores,
)

from ..widgets import SKIPPED, ChoiceList, SliderSet, TextEntry

__all__ = ["QuestionnaireFlow", "FormFlow"]

_TITLES = {s[0]: s[1] for s in TLX_SCALES}


class _Flow:
    """A sequence of widgets; ``_next()`` returns the next one from the answers so far
    (None when finished)."""

    def __init__(self):
        self.widget = None
        self.done = False

    def _advance(self) -> None:
        self.widget = self._next()
        self.done = self.widget is None

    def handle_event(self, ev, size) -> bool:
        if self.widget is not None and self.widget.handle_event(ev, size):
            self._answered(self.widget)
            self._advance()
        return self.done

    def draw(self, surface) -> None:
        if self.widget is not None:
            self.widget.draw(surface)


class QuestionnaireFlow(_Flow):
    """After a trial: NASA-TLX (with the optional pairwise weighting) and the
    handling-qualities rating, in the order given (``names`` from ``tlx``,
    ``handling``). ``record()`` is the sidecar's ``questionnaires``."""

    def __init__(self, names, pairwise: bool = False, subject: str = "ship"):
        super().__init__()
        self.names, self.pairwise, self.subject = list(names), pairwise, subject
        self.answers: dict = {}
        self._tlx, self._choices, self._tree, self._rating = None, [], {}, None
        self._stage = None
        self._advance()

    def _next(self):
        while True:
            if self._stage is None:
                if not self.names:
                    return None
                self._stage = self.names.pop(0)
                self._pending = None
            w = getattr(self, f"_next_{self._stage}")()
            if w is not None:
                return w
            self._stage = None

    # ---------------------------------------------------------------- TLX
    def _next_tlx(self):
        if self._tlx is None:
            return SliderSet("How was the trial you have just done?", TLX_SCALES)
        if self._tlx == SKIPPED:
            self.answers["tlx"] = {"skipped": True}
            return None
        if self.pairwise and len(self._choices) < len(TLX_PAIRS) and self._choices[-1:] != [SKIPPED]:
            a, b = TLX_PAIRS[len(self._choices)]
            return ChoiceList(f"Workload comparison {len(self._choices) + 1} of {len(TLX_PAIRS)}",
                              "Which of the two contributed more to the workload of this trial?",
                              [_TITLES[a], _TITLES[b]])
        choices = [c for c in self._choices if c != SKIPPED]
        full = self.pairwise and len(choices) == len(TLX_PAIRS)
        self.answers["tlx"] = tlx_scores(self._tlx, choices if full else None)
        if self.pairwise and not full:
            self.answers["tlx"]["pairwise_skipped"] = True
        return None

    # ----------------------------------------------------------- handling
    def _next_handling(self):
        if self._rating is not None:
            if self._rating == SKIPPED:
                self.answers["handling"] = {"skipped": True, "answers": dict(self._tree)}
            else:
                self.answers["handling"] = {"rating": self._rating, "answers": dict(self._tree)}
            return None
        band = handling_band(self._tree)
        if band is None:
            key, question = next((k, q) for k, q in HANDLING_QUESTIONS if k not in self._tree)
            return ChoiceList(f"How did the {self.subject} handle?", question, ["Yes", "No"])
        options = HANDLING_BANDS[band]
        return ChoiceList(f"Rate the {self.subject}'s handling", "Which describes it best?",
                          [f"{n}: {d}" for n, d in options], numbers=[n for n, _ in options],
                          note="press the rating's number (0 for 10)" if 10 in dict(options)
                          else "press the rating's number")

    def _answered(self, widget) -> None:
        v = widget.value
        if self._stage == "tlx":
            if self._tlx is None:
                self._tlx = v
            else:
                self._choices.append(SKIPPED if v == SKIPPED else next(
                    k for k, t in _TITLES.items() if t == v))
        elif self._stage == "handling":
            band = handling_band(self._tree)
            if v == SKIPPED:
                self._rating = SKIPPED
            elif band is None:
                key = next(k for k, _ in HANDLING_QUESTIONS if k not in self._tree)
                self._tree[key] = v == "Yes"
            else:
                self._rating = int(v.split(":", 1)[0])

    def record(self) -> dict:
        return dict(self.answers)


class FormFlow(_Flow):
    """The participant form: the configured items of experiments.participants."""

    def __init__(self, items):
        super().__init__()
        self.items = list(items)
        self.answers: dict = {}
        self._advance()

    def _next(self):
        if len(self.answers) == len(self.items):
            return None
        item = self.items[len(self.answers)]
        question, choices = FORM_CHOICES[item]
        title = f"About you ({len(self.answers) + 1} of {len(self.items)})"
        if choices is None:
            return TextEntry(title, question)
        return ChoiceList(title, question, choices, note="every question is optional")

    def _answered(self, widget) -> None:
        self.answers[self.items[len(self.answers)]] = widget.value

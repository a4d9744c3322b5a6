"""The script runner: a pure, synchronous state machine from timestamped inputs to behaviors.

Inputs are tracker observations, recognised phrases, commands and bare time, each with its time `t`
(seconds, any origin; a `t` earlier than one already seen counts as that later time). Each input
returns a RunnerOutput: the mode, the current step and its behavior, the ControlRequest for `t` (None
in manual mode: the daemon releases control), the transitions it caused and the feedback to speak.

Semantics (the paper's, made exact):
* The runner starts in manual mode on the first script's first step. Cues are not watched and steps
  do not advance by themselves in manual mode; next, restart and call phrases still move the script.
* Going automatic (re)starts the current step at that time: its behavior runs from the beginning and
  its cue is watched afresh; a Transition with from_step None marks the blend out of manual control.
* A step's behavior runs while its cue is awaited; only the current step's cue is watched. A step
  with no cue lasts until a command. A cue's watcher begins with its step: a condition already true
  when the step starts fires on the step's first observation (after its `after_s`), never on the input
  that started the step. So each input makes at most one transition.
* Commands and call phrases work at any time; a command or call phrase acts and no cue is judged on
  that input. next past the last step, automatic when automatic, manual when manual do nothing.
* When the last step's cue fires the runner stays on that step, its behavior running, and says so.
* A phrase that does nothing now (another step's cue, a cue in manual mode or after the end, a
  phrase this file does not use) is ignored, with feedback, and causes no transition.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from behaviors.base import Behavior
from cues.base import Cue, CueInput, CueWatcher
from lookout.control.request import ControlRequest
from lookout.errors import ScriptError
from lookout.observations import FrameObservation
from lookout.script.model import COMMAND_NAMES, CommandName, Script, ScriptFile
from lookout.script.phrases import normalise_phrase

Mode = Literal["manual", "automatic"]
FeedbackKind = Literal["mode", "cue", "end", "step", "script", "ignored"]


@dataclass(frozen=True, slots=True)
class Feedback:
    """Something to tell the operator at time `t`, as text to speak."""

    t: float
    kind: FeedbackKind
    text: str


@dataclass(frozen=True, slots=True)
class Transition:
    """A change of active behavior at `t`; the controller blends over `transition_s` (the new step's).

    `from_step` is None when automatic mode takes over from manual control.
    """

    t: float
    from_step: int | None
    to_step: int
    transition_s: float
    from_script: str | None
    to_script: str


@dataclass(frozen=True, slots=True)
class RunnerOutput:
    """The runner's state after one input, and what that input caused."""

    t: float
    mode: Mode
    script_id: str
    step_index: int
    step_started_t: float
    behavior: Behavior
    request: ControlRequest | None
    ended: bool
    transitions: tuple[Transition, ...] = ()
    feedback: tuple[Feedback, ...] = ()


class ScriptRunner:
    """Runs the scripts of one validated script file; feed it inputs in time order."""

    def __init__(
        self,
        script_file: ScriptFile,
        frame_of_reference: Callable[[FrameObservation], FrameObservation] | None = None,
    ) -> None:
        """`frame_of_reference` re-expresses each observation in the frame the script's screen geometry
        is given in (the star camera's, at its zoom) before cues judge it; None: as observed."""
        self._file = script_file
        self._frame_of_reference = frame_of_reference
        commands = script_file.commands
        self._commands: dict[str, CommandName] = {commands.phrase(name): name for name in COMMAND_NAMES}
        self._calls = {s.call_phrase: s.id for s in script_file.scripts if s.call_phrase}
        self._script_ids = {s.id for s in script_file.scripts}
        cues = [step.until for s in script_file.scripts for step in s.steps if step.until is not None]
        self._cue_phrases = {phrase for cue in cues for phrase in cue.phrases()}
        self._started = False
        self._t = float("-inf")
        self._mode: Mode = "manual"
        self._script: Script = script_file.scripts[0]
        self._step = 0
        self._step_t = 0.0
        self._watcher: CueWatcher | None = None
        self._ended = False
        self._transitions: list[Transition] = []
        self._feedback: list[Feedback] = []

    def start(self, t: float) -> RunnerOutput:
        """(Re)start in manual mode on the first script's first step; the first input does it implicitly."""
        self._reset(t)
        return self._output(t)

    def observe(self, observation: FrameObservation) -> RunnerOutput:
        """Feed one frame's tracker observations; condition and time cues are judged on them."""
        t = self._begin(observation.t)
        if self._frame_of_reference is not None:
            observation = self._frame_of_reference(observation)
        self._judge(CueInput(t, observation=observation))
        return self._output(t)

    def tick(self, t: float) -> RunnerOutput:
        """Let time pass with no other input (elapsed cues, held conditions)."""
        t = self._begin(t)
        self._judge(CueInput(t))
        return self._output(t)

    def hear(self, t: float, phrase: str) -> RunnerOutput:
        """Feed a recognised phrase: a command, a call phrase, the current cue, or ignored."""
        t = self._begin(t)
        heard = normalise_phrase(phrase)
        if heard in self._commands:
            return self.command(t, self._commands[heard])
        if heard in self._calls:
            return self.call(t, self._calls[heard])
        cue = self._cue
        current = cue is not None and heard in cue.phrases()
        watching = self._mode == "automatic" and self._watcher is not None
        self._judge(CueInput(t, phrase=heard))
        if not (current and watching):
            why = self._why_ignored(heard, current)
            self._say(t, "ignored", f"Heard {heard or 'nothing'}: {why}; ignored.")
        return self._output(t)

    def command(self, t: float, name: CommandName) -> RunnerOutput:
        """Carry out command `name` (automatic, manual, next or restart; ScriptError otherwise) at `t`."""
        t = self._begin(t)
        if name == "automatic":
            if self._mode == "automatic":
                self._say(t, "ignored", "Already automatic.")
            else:
                self._mode = "automatic"
                self._enter(t, self._script, self._step, from_manual=True)
                self._say(t, "mode", f"Automatic. {self._where()}.")
        elif name == "manual":
            if self._mode == "manual":
                self._say(t, "ignored", "Already manual.")
            else:
                self._mode, self._watcher = "manual", None
                self._say(t, "mode", f"Manual. Control released on {self._where()}.")
        elif name == "next":
            if self._step + 1 >= len(self._script.steps):
                self._say(t, "ignored", f"Already on the last step of {self._script.id}.")
            else:
                self._enter(t, self._script, self._step + 1)
                self._say(t, "step", f"Next. {self._where()}{self._manual_note()}.")
        elif name == "restart":
            self._enter(t, self._script, 0)
            self._say(t, "step", f"Restart. {self._where()}{self._manual_note()}.")
        else:
            raise ScriptError(
                [("commands", f"unknown command {name!r}; use one of {', '.join(COMMAND_NAMES)}")]
            )
        return self._output(t)

    def call(self, t: float, script_id: str) -> RunnerOutput:
        """Jump to the first step of script `script_id`, as its call phrase does (ScriptError if none)."""
        t = self._begin(t)
        if script_id not in self._script_ids:
            raise ScriptError([("scripts", f"no script with id {script_id!r}")])
        self._enter(t, self._file.script(script_id), 0)
        self._say(t, "script", f"Script {self._where()}{self._manual_note()}.")
        return self._output(t)

    def request(self, t: float) -> ControlRequest | None:
        """What the active behavior asks of the controller at `t`; None in manual mode."""
        if self._mode == "manual" or not self._started:
            return None
        return self._behavior.request(max(t - self._step_t, 0.0))

    @property
    def mode(self) -> Mode:
        """manual or automatic."""
        return self._mode

    @property
    def _behavior(self) -> Behavior:
        return self._script.steps[self._step].behavior

    @property
    def _cue(self) -> Cue | None:
        return self._script.steps[self._step].until

    def _reset(self, t: float) -> None:
        self._started, self._t = True, t
        self._mode, self._script, self._step, self._step_t = "manual", self._file.scripts[0], 0, t
        self._watcher, self._ended = None, False
        say = self._file.commands.automatic
        self._say(t, "mode", f"Manual mode. {self._where()}. Say {say} for automatic.")

    def _begin(self, t: float) -> float:
        if not self._started:
            self._reset(t)
        self._t = max(self._t, t)
        return self._t

    def _judge(self, inp: CueInput) -> None:
        if self._mode != "automatic" or self._watcher is None or not self._watcher.update(inp):
            return
        cue = self._cue
        said = cue.describe() if cue is not None else "cue"
        if self._step + 1 < len(self._script.steps):
            self._enter(inp.t, self._script, self._step + 1)
            self._say(inp.t, "cue", f"Cue: {said}. {self._where()}.")
        else:
            self._watcher, self._ended = None, True
            self._say(inp.t, "end", f"Cue: {said}. End of {self._script.id}; holding the last step.")

    def _enter(self, t: float, script: Script, step: int, from_manual: bool = False) -> None:
        if self._mode == "automatic":
            behavior = script.steps[step].behavior
            from_step = None if from_manual else self._step
            from_script = None if from_manual else self._script.id
            transition = Transition(t, from_step, step, behavior.transition_s, from_script, script.id)
            self._transitions.append(transition)
        self._script, self._step, self._step_t, self._ended = script, step, t, False
        cue = script.steps[step].until
        self._watcher = cue.watch(t) if cue is not None and self._mode == "automatic" else None

    def _why_ignored(self, heard: str, current: bool) -> str:
        if heard not in self._cue_phrases:
            return "not a phrase of this script file"
        if self._ended:
            return f"{self._script.id} has ended"
        return "manual mode" if current else "not the cue now"

    def _where(self) -> str:
        count = len(self._script.steps)
        return f"{self._script.id}, step {self._step + 1} of {count}: {self._behavior.describe()}"

    def _manual_note(self) -> str:
        return ", in manual mode" if self._mode == "manual" else ""

    def _say(self, t: float, kind: FeedbackKind, text: str) -> None:
        self._feedback.append(Feedback(t, kind, text))

    def _output(self, t: float) -> RunnerOutput:
        out = RunnerOutput(
            t=t,
            mode=self._mode,
            script_id=self._script.id,
            step_index=self._step,
            step_started_t=self._step_t,
            behavior=self._behavior,
            request=self.request(t),
            ended=self._ended,
            transitions=tuple(self._transitions),
            feedback=tuple(self._feedback),
        )
        self._transitions.clear()
        self._feedback.clear()
        return out

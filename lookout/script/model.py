"""The version-1 script file model: actors, commands, scripts of steps (a behavior and its cue).

The `behavior` and `until` unions are assembled from the behaviors/ and cues/ registries, so a new
kind is a new module there. Every object is frozen. Validate files with lookout.script.loader, which
adds the cross-field checks (declared actors, unique ids, phrases that sound alike).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Literal, Union

from pydantic import ConfigDict, Field
from pydantic.config import JsonDict

from behaviors import behavior_types
from behaviors.base import Behavior
from cues import cue_types
from cues.base import Cue
from lookout.script.fields import ActorId, Phrase, ScriptId, ScriptPart

SCRIPT_VERSION = 1
"""The script file version this LookOut reads."""

CommandName = Literal["automatic", "manual", "next", "restart"]
COMMAND_NAMES: tuple[CommandName, ...] = ("automatic", "manual", "next", "restart")

ActorKind = Literal["person", "bicycle", "car"]

if TYPE_CHECKING:
    AnyBehavior = Behavior
    AnyCue = Cue
else:
    AnyBehavior = Annotated[Union[tuple(behavior_types().values())], Field(discriminator="type")]  # noqa: UP007
    AnyCue = Annotated[Union[tuple(cue_types().values())], Field(discriminator="type")]  # noqa: UP007


class Actor(ScriptPart):
    """An actor the operator enrolls on set: a name and what the detector should look for."""

    id: ActorId
    kind: ActorKind = "person"


class Commands(ScriptPart):
    """The spoken commands, heard at any time."""

    automatic: Phrase = Field("lookout go", description="Switch to automatic mode (the script drives)")
    manual: Phrase = Field("lookout stop", description="Switch to manual mode (control released)")
    next: Phrase = Field("lookout next", description="Go on to the next step now")
    restart: Phrase = Field("lookout again", description="Restart the current script from its first step")

    def phrase(self, name: CommandName) -> str:
        """The phrase of command `name`."""
        phrase: str = getattr(self, name)
        return phrase


class Step(ScriptPart):
    """A behavior that runs until its cue fires; with no cue it runs until a command."""

    behavior: AnyBehavior
    until: AnyCue | None = None


class Script(ScriptPart):
    """A sequence of steps, called by speaking its call phrase."""

    id: ScriptId
    call_phrase: Phrase | None = Field(None, description="Spoken at any time to jump to this script")
    steps: tuple[Step, ...] = Field(min_length=1)


def _schema_header(schema: JsonDict) -> None:
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"


class ScriptFile(ScriptPart):
    """A LookOut script file (version 1): actors, commands and one or more scripts."""

    model_config = ConfigDict(json_schema_extra=_schema_header, title="LookOut script file")

    lookout_script_version: Literal[1] = Field(description="Always 1 for this format")
    name: str = Field(min_length=1, max_length=200)
    actors: tuple[Actor, ...] = ()
    commands: Commands = Field(default_factory=Commands)
    scripts: tuple[Script, ...] = Field(min_length=1)

    def script(self, script_id: str) -> Script:
        """The script with id `script_id` (KeyError if there is none)."""
        for script in self.scripts:
            if script.id == script_id:
                return script
        raise KeyError(script_id)

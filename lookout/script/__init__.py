"""Scripts: the version-1 file model, the phrase check, the loader and the runner state machine.

Import the parts from their modules (lookout.script.model, .loader, .runner, .phrases); this package
stays light so that behaviors/ and cues/ can use lookout.script.fields without an import cycle.
"""

"""The browser script editor: Blockly blocks for scripts, behaviors and cues, served by aiohttp."""

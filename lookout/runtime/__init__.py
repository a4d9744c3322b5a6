"""The asyncio runtime: supervisor, shared state, queues, clock and the daemon that wires the tasks."""

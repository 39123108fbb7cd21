"""giveway: learning decentralised multi-robot give-way behaviour through narrow gaps."""

__version__ = "0.1.0"

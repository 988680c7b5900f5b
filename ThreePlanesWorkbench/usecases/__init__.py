"""Use cases: what the CLI, the document layer and the GUI do with the engine, said once."""

"""What a run and a batch write: the run folder and its ownership, atomic writes, mesh files, the
manifest and checkpoints, USD, preview pictures and contact sheets (docs/architecture.md)."""

"""Post-processing of ribbon solutions: pictures and derived quantities."""

"""The study core: what both running and analysing a study build on."""

"""Running a study into its run folder."""

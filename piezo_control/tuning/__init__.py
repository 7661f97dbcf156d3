"""`piezo tune`: a complete controller parameter file for a stage from one identification
record, designed on the identified model (docs/tuning.md)."""

"""CleanNav's pipeline stages (fcrno2, perception, d3qn, evaluation, report) and what they share: files,
checkpoints, loggers, config checks, the device and seeding."""

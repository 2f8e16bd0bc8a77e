"""Hardware stage: pool log format, merge into episode logs, 36-pair scoring, pool twin."""

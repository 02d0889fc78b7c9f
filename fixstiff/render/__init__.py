"""What a person reads: text tables, plots and CI report formats."""

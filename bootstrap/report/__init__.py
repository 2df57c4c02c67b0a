"""Outputs people read: results tables, figures and console output, from run logs and result records."""

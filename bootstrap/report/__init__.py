"""Outputs people read: results tables, figures, frames and videos."""

"""Turns a `throwbench suite` results folder into report.md with figures (reports/render.sh)."""

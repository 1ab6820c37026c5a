"""Plots: instance maps, Gantt charts, benchmark figures (matplotlib, Agg back end)."""

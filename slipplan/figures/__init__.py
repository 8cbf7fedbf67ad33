"""Figures 3-10 of the paper and the study figure, drawn from stored Parquet results only."""

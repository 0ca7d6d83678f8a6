"""The in-process simulator behind uuv-sim: the pilot against the plant, its figures of merit and
plots, and Monte Carlo campaigns (draws, chunks of lanes, local workers or Dask)."""

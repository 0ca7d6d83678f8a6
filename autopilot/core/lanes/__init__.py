"""One vehicle on floats or a batch on numpy arrays, one lane each: the elementwise helpers and
the slots for compiled kernels."""

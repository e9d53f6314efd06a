"""Planning with motion primitives (paper Sec. V): scenarios, geometry, costs and solvers."""

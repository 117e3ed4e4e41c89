"""Reading and writing what outlives a process: scenario files, the feasible-set cache with
atomic writes and locks, and the results store."""

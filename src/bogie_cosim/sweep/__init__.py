"""Many runs: sweep definitions, the parallel resumable engine, its workers and backends, results, plot."""

"""Run one scenario: the runner (simulate, record, summarise), the bogie observers, the run plots."""

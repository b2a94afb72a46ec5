"""Fuzz tests of the scenario reader (issue 10, item 7): mutator, worker, harness, driver."""

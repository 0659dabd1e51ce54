# C tests: added below

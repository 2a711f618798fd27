"""The command line: the one table of options and scenario-file keys, scenario files and
the commands."""

"""What each `dawr-mj` command does once its arguments are parsed, a module per concern; the parser
and the dispatch are `dawr_mj.runners.cli`. Each command imports what it needs when it runs."""

"""One run, start to finish: the loop feeds its recorders, and the run folder is written whole.

``runner`` runs plans chunk by chunk into their recorders; ``folders`` builds each run folder beside
the old one under a lock and swaps it in when complete.
"""

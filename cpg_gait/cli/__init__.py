"""The command line ``cpg_sim``: simulate, walk, calibrate, draw the paper's figures."""

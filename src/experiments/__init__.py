"""experiments: the Hydra pipeline that plans box-pushing runs, writes their files and reports."""

"""The default equivalence margin and ROPE, named once for the config schema and the report."""

# +-1 % of the baseline's median: TOST's margin and the Bayesian tests' region of practical
# equivalence, unless report.confirmatory.equivalence_margin says otherwise
DEFAULT_MARGIN = 0.01

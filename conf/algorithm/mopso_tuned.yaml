# Opt-in tuned MOPSO (not the paper's): SMPSO-style constriction and velocity limit
# (Nebro et al. 2009), polynomial mutation, variables stopped at their bounds.
# On ZDT1-3 at 25,000 evaluations it reaches IGD <= 0.01 where the faithful defaults do
# not (docs/mopso.md has the measured table). Use: python -m experiments run algorithm=mopso_tuned
defaults:
  - mopso                # every key as in mopso.yaml, then the changes below
  - _self_

name: mopso_tuned
label: MOPSO-tuned
w: 0.1
velocity: smpso
mutation: polynomial
boundary_velocity: 0.0

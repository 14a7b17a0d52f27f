# SMS-EMOA (Beume, Naujoks & Emmerich 2007) as implemented by pymoo:
# pymoo.algorithms.moo.sms.SMSEMOA. Survival removes the member of the last front with
# the least hypervolume contribution; constraints by Deb's rules (feasible first, then
# least violation) in the tournament and the survival. pymoo's default generation size
# (n_offsprings = pop_size), not the original steady state (one offspring per generation,
# which would be 10,000 generations per step). Schema: experiments.config.schema.SMSEMOAConfig.
defaults:
  - /smsemoa_schema@_here_
  - _self_

_target_: pymoo.algorithms.moo.sms.SMSEMOA
name: smsemoa
label: SMS-EMOA        # display name in tables
pop_size: 100          # population (same key and default as the others)
crossover:
  _target_: boxpush.operators.SBX   # pymoo's SBX, power portable
  eta: 15.0            # SBX distribution index (pymoo default)
  prob: 0.9            # SBX crossover probability (pymoo default)
mutation:
  _target_: boxpush.operators.PM     # pymoo's PM, power portable
  eta: 20.0            # polynomial mutation distribution index (pymoo default)
n_offsprings: null     # offspring per generation; null: pop_size
normalize: true        # normalise objectives before the hypervolume contributions
eliminate_duplicates: true
survival:              # pymoo's, ties sorted stably: the same on every CPU (boxpush.operators)
  _target_: boxpush.operators.LeastHypervolumeContributionSurvival

# A generated arena: boxpush.arena_generator draws it from arena.generator_seed and the
# distribution's parameters below (docs/tuning.md#the-arena-generator). Its walls, start, goal
# and obstacles are resolved from them, so a run's config, config_hash and summary.json hold
# the generated geometry as for a hand-made arena. Same seed and parameters: the same arena,
# bit for bit, on every CPU. Use: python -m experiments run arena=generated arena.generator_seed=3
# Schema: experiments.config.schema.GeneratedArenaConfig.
defaults:
  - /generated_arena_schema@_here_
  - _self_

name: generated
generator_seed: 0          # the generator's seed (numpy default_rng)
generator:                 # boxpush.arena_generator.GeneratorParams
  width_m: 20.0            # walls: [0, width_m] x [0, height_m] [m]
  height_m: 12.0
  obstacles: 6             # convex obstacles (they may overlap)
  radius_min_m: 0.8        # circumradius of an obstacle, uniform in this range [m]
  radius_max_m: 1.8
  vertices_min: 3          # vertices of an obstacle, uniform in this range
  vertices_max: 6
  clear_m: 1.5             # [m] every obstacle keeps this distance from the start and the goal
  band: 0.25               # start in the left band, goal in the right one (fraction of width)
# resolved from the two keys above (experiments.config.generated): do not set them
bounds: ${generated_arena:bounds,${.generator_seed},${.generator}}
start: ${generated_arena:start,${.generator_seed},${.generator}}
goal: ${generated_arena:goal,${.generator_seed},${.generator}}
obstacles: ${generated_arena:obstacles,${.generator_seed},${.generator}}

# MOPSO's search space (keys of conf/algorithm/mopso.yaml; the rest stay as there).
pop_size: {type: categorical, choices: [50, 100, 200]}   # divides every budget
archive_size: {type: int, low: 50, high: 200}
n_div: {type: int, low: 5, high: 50}
w: {type: float, low: 0.0, high: 0.9}
mutation_rate: {type: float, low: 0.05, high: 1.0, log: true}
grid_fitness_x: {type: float, low: 1.0, high: 20.0}
velocity: {type: categorical, choices: [coello, smpso]}
mutation: {type: categorical, choices: [coello, polynomial]}

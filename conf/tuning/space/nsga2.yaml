# NSGA-II's search space (keys of conf/algorithm/nsga2.yaml; the rest stay as there).
pop_size: {type: categorical, choices: [50, 100, 200]}   # divides every budget
crossover.eta: {type: float, low: 2.0, high: 40.0}
crossover.prob: {type: float, low: 0.5, high: 1.0}
mutation.eta: {type: float, low: 5.0, high: 50.0}

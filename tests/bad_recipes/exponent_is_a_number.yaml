# YAML 1.1 would read 1e3 as the string "1e3"; growcli reads it as a number, which is not an int.
# expect: 6:43 solver.max_iterations | got the number 1000 (expected an integer; write 1000)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
solver: {tolerance: 1e-7, max_iterations: 1e3}

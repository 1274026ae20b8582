# The run folder is named after the recipe: a name that is a path must be refused.
# expect: 3:7 name | got the string '.' (expected a file stem of at most 64 characters that does not start with '.' nor end in '.previous')
name: "."
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}

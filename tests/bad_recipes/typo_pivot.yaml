# expect: 5:17 output.pivot | got the string 'bsae' (did you mean 'base'? expected 'base', 'centroid' or 'origin')
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output: {pivot: bsae}

# expect: 6:59 tools.0.spot.kernel | got the string 'gauss' (did you mean 'gaussian'? expected 'gaussian', 'smooth', 'linear' or 'constant')
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: a, at: {vertex: 0}, radius: 0.3, kernel: gauss, growth: {d1: 1.1, d2: 1.1}}

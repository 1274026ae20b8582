# expect: 6:11 constraints.0.pin.select | unknown key 'boundry' here (did you mean 'boundary'?
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
constraints:
  - pin: {select: {boundry: {within: 0.1}}}

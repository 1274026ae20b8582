# nested rings: a neighbour table of the whole mesh, built ring after ring.
# expect: 6:33 contact.rings | got the integer 1000000 (expected <= 64)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
contact: {enabled: true, rings: 1000000}

# 64 rings on a fine sphere: 1.2e9 neighbour entries to build.
# expect: 6:33 contact.rings | 64 rings on the initial 5,762 vertices take about 1,188,043,732 contact neighbour entries to build, over limits.max_ring_entries = 50,000,000 (fewer rings, a coarser mesh, or --set limits.max_ring_entries=1188043732)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.05}
time: {duration: 1.0, step: 0.1}
contact: {enabled: true, rings: 64}

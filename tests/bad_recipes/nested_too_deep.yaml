# Nesting is bounded before PyYAML composes the tree (its composer recurses per level).
# expect: 4:45 - | the YAML is nested more than 32 levels deep
name: x
description: [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}

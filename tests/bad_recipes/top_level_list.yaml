# expect: 2:1 - | the recipe is a list (expected a mapping
- name: t
- mesh: {shape: disc}

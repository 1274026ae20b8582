# Every problem is reported at once, in file order.
# expect: 7:29 mesh.radius | got the string 'big' (expected a number)
# expect: 8:23 material.thickness | got the integer 0 (expected > 0)
# expect: 9:1 time.step | missing required key 'step'
# expect: 10:20 output.formats.0 | got the string 'PLY'
name: t
mesh: {shape: disc, radius: big, edge: 0.2}
material: {thickness: 0}
time: {duration: 1.0}
output: {formats: [PLY]}

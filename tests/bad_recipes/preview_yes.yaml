# expect: 5:19 output.preview | got the string 'yes' (expected true, false or a mapping)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output: {preview: yes}

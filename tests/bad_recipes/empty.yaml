# expect: 1:1 - | the recipe is empty

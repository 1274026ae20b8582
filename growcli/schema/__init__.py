"""The recipe's building blocks, below the tool kinds: constrained types and the strict base model
(``blocks``), the YAML tree with positions (``yamltree``), the sections (``sections``: mesh,
material, time, selectors, regions, ...) and what tool bodies are made of (``tool_parts``).

Each tool kind declares its body model in its own module on these (growcli/tools/); the recipe
(growcli/recipe/) assembles its ``tools:`` list from the kind registry. Nothing here imports the
tools or the recipe.
"""

"""Growth tools (paper §4; docs/model.md): a recipe's ``growth``, ``tools`` and ``events`` as a growth field.

:class:`~.toolset.ToolSet` sums the log metric of every tool kind of the registry
(:mod:`.registry`): spots (:mod:`.spots`), curves (:mod:`.curves`), surface tools
(:mod:`.surfaces`) and the blades rules spawn (:mod:`.leaves`), each a :class:`~.base.ToolKind`
declaring its recipe body model beside its behaviour. Kernels and activation curves are in
:mod:`.kernels`; selectors and regions in :mod:`growcli.selectors`. The recipe side of every field is
documented in docs/recipes.md. Nothing is re-exported: import each name from its module.
"""

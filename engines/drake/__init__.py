"""Drake (MultibodyPlant) backend; the registry imports :mod:`.backend` only when asked for it.

Modules: :mod:`.settings` (tunables, no Drake), :mod:`.meshes` (OBJ writers, no Drake),
:mod:`.model` (the MultibodyPlant diagram), :mod:`.backend` (:class:`DrakeSimulator`).
"""

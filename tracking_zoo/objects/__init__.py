"""Objects, dense grasp labels and grasp evaluation.

Submodules (imported explicitly; they pull in trimesh / open3d):

* :mod:`.library` -- the procedural object sets (``seen`` / ``similar`` / ``novel`` / ``train``)
  and folders of mesh files.
* :mod:`.shapes` -- the procedural shape families; :mod:`.texture` -- their surface texture.
* :mod:`.annotation` -- GraspNet-style dense labels per object (cached).
* :mod:`.contacts` -- the contact / antipodal / gripper-collision tests shared by labels and evaluation.
* :mod:`.scene_labels` -- per-object labels moved into a scene and filtered.
* :mod:`.references` -- reference grasps of a scene, their contacts and presence (every dataset).
* :mod:`.grasp_quality` -- scoring arbitrary predicted grasps against object meshes.
* :mod:`.detector_eval` -- the ``detector_eval`` experiment (AP at mu 0.4 / 0.8).
* :mod:`.render` -- a minimal ray-cast depth camera for table scenes (benchmarks, tests).

Benchmarks: ``benchmarks/bench_annotation.py`` (labelling time and label statistics per object)
and ``benchmarks/bench_antipodal.py`` (the analytic detector's ms/frame).
"""

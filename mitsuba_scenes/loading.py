"""Loading a scene so that it is the same scene in every process.

Mitsuba's loader, asked to optimize (its default), merges the meshes that share a
material through a hash map keyed by object addresses: the order of the scene's
shapes — and of its area lights — then changes from process to process. A path
tracer picks a light by its index, so a scene with two area lights rendered with
the same seed gave two different images across eight processes; radiosity numbers
its patches in shape order. Without the merge, shapes and lights keep the order
they are written in, and the same scene and seed give the same image bit for bit.
What is given up is a smaller acceleration structure for scenes made of many small
meshes of one material; the images of a scene are the same either way (checked for
``path`` and ``local`` on the Cornell box).
"""

import mitsuba as mi

__all__ = ["load_dict", "LOADER_OPTIONS"]

# keyword arguments of every mi.load_dict / load_file / load_string that loads a whole scene
LOADER_OPTIONS = {"optimize": False}


def load_dict(scene_dict: dict) -> "mi.Scene":
    """``mi.load_dict(scene_dict)`` in a fixed order of shapes and lights (see the module's text).

    Examples
    --------
    >>> import mitsuba_scenes
    >>> scene = load_dict(mitsuba_scenes.build("cornell-box", resolution=16))
    >>> [shape.id() for shape in scene.shapes()][:3]
    ['floor', 'ceiling', 'back']
    """
    return mi.load_dict(scene_dict, **LOADER_OPTIONS)

"""Models of what the lab simulates, one class per thing, no PyBullet.

``lab.models.objects``: the screwed object kinds (bolt, bottle cap, faucet), each owning its
data-sheet facts (grip height and width, part radius, grip symmetry, end stop, lead) and its
body description (URDF template values, collision shapes, fixture). ``object_model(scenario)``
is the one lookup the rest of the lab calls; a new object kind is one new class there plus its
URDF template in ``urdf/``. ``lab.models.robot``: the robot description read once from the
URDF. ``lab.models.superquadric``: the obstacle surface and its one sampler.
"""

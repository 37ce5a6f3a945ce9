#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
# Writes the small BVH fixtures of this folder and their *.expected.json files. The expected
# world positions come from the plain-Python FK below (explicit 3x3 matrix products, degrees,
# channels composed in listed order, position channels replacing the OFFSET), which shares no
# code with the C++ reader. Run from this folder: python3 make_fixtures.py
import json
import math


def rot(axis, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    if axis == 0:
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if axis == 1:
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(m, v):
    return [sum(m[i][k] * v[k] for k in range(3)) for i in range(3)]


def parse(text):
    toks = text.replace('{', ' { ').replace('}', ' } ').split()
    joints, stack, i = [], [], 0
    end_sites = []
    while toks[i].upper() != 'MOTION':
        t = toks[i].upper()
        if t in ('ROOT', 'JOINT'):
            joints.append({'name': toks[i + 1], 'parent': stack[-1] if stack else None, 'offset': None, 'channels': []})
            stack.append(len(joints) - 1)
            i += 3
        elif t == 'END':
            end_sites.append({'parent': stack[-1]})
            stack.append(('end', len(end_sites) - 1))
            i += 3
        elif t == 'OFFSET':
            v = [float(x) for x in toks[i + 1:i + 4]]
            if isinstance(stack[-1], tuple):
                end_sites[stack[-1][1]]['offset'] = v
            else:
                joints[stack[-1]]['offset'] = v
            i += 4
        elif t == 'CHANNELS':
            n = int(toks[i + 1])
            joints[stack[-1]]['channels'] = toks[i + 2:i + 2 + n]
            i += 2 + n
        elif t == '}':
            stack.pop()
            i += 1
        else:
            i += 1
    lines = [l for l in text.splitlines() if l.strip()]
    k = [n for n, l in enumerate(lines) if l.strip().lower().startswith('frame time')][0]
    rows = [[float(x) for x in l.split()] for l in lines[k + 1:]]
    return joints, end_sites, rows


def fk(joints, end_sites, row):
    world, pos, col = [], [], 0
    for j in joints:
        r = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        t = list(j['offset'])
        has_pos = any(c.lower().endswith('position') for c in j['channels'])
        if has_pos:
            t = [0.0, 0.0, 0.0]
        for c in j['channels']:
            axis = 'xyz'.index(c[0].lower())
            v = row[col]
            col += 1
            if c.lower().endswith('position'):
                t[axis] = v
            else:
                r = mul(r, rot(axis, v))
        if j['parent'] is None:
            world.append((r, t))
        else:
            pr, pt = world[j['parent']]
            world.append((mul(pr, r), [a + b for a, b in zip(pt, apply(pr, t))]))
        pos.append(world[-1][1])
    ends = []
    for e in end_sites:
        pr, pt = world[e['parent']]
        ends.append([a + b for a, b in zip(pt, apply(pr, e['offset']))])
    return pos, ends


def root_with_joint(root, root_offset, root_channels, joint, joint_offset, joint_channels, site_offset=None):
    """A tab-indented ROOT block holding one JOINT, with an End Site when site_offset is given."""
    lines = ['ROOT ' + root, '{', '\tOFFSET ' + root_offset,
             '\tCHANNELS %d %s' % (len(root_channels.split()), root_channels),
             '\tJOINT ' + joint, '\t{', '\t\tOFFSET ' + joint_offset,
             '\t\tCHANNELS %d %s' % (len(joint_channels.split()), joint_channels)]
    if site_offset is not None:
        lines += ['\t\tEnd Site', '\t\t{', '\t\t\tOFFSET ' + site_offset, '\t\t}']
    return '\n'.join(lines + ['\t}', '}']) + '\n'


def write(name, text, newline='\n'):
    with open(name, 'w', newline='') as f:
        f.write(text.replace('\n', newline))


def write_expected(name, text):
    joints, end_sites, rows = parse(text)
    frames = list(range(len(rows)))
    positions, ends = [], [[] for _ in end_sites]
    for row in rows:
        p, e = fk(joints, end_sites, row)
        positions.append([[round(x, 12) for x in v] for v in p])
        for n, v in enumerate(e):
            ends[n].append([round(x, 12) for x in v])
    out = {'producer': 'tests/data/bvh/make_fixtures.py (plain-Python FK, explicit matrices)',
           'frame_count': len(rows), 'frames': frames,
           'joints': [j['name'] for j in joints],
           'parents': [None if j['parent'] is None else joints[j['parent']]['name'] for j in joints],
           'positions': positions,
           'end_sites': [{'parent': joints[e['parent']]['name'], 'positions': ends[n]} for n, e in enumerate(end_sites)]}
    with open(name + '.expected.json', 'w') as f:
        json.dump(out, f, indent=1)
        f.write('\n')


ORDERS = ['XYZ', 'XZY', 'YXZ', 'YZX', 'ZXY', 'ZYX']  # listed order in CHANNELS

rotation_orders = ['HIERARCHY', 'ROOT Hips', '{', '\tOFFSET 0 0 0',
                   '\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation']
for n, o in enumerate(ORDERS):
    rotation_orders += ['\tJOINT Listed%s' % o, '\t{', '\t\tOFFSET %d 2 0' % (n - 3),
                        '\t\tCHANNELS 3 ' + ' '.join(a + 'rotation' for a in o),
                        '\t\tEnd Site', '\t\t{', '\t\t\tOFFSET 0 3 1', '\t\t}', '\t}']
rotation_orders += ['}', 'MOTION', 'Frames: 3', 'Frame Time: 0.0333333']
rows = [[1, 2, 3, 10, 20, 30], [0, 0, 0, 0, 0, 0], [-4, 5, 6, -170, 89, 45]]
angles = [[30, 45, 60], [90, 90, 90], [-120, 10, 200]]
for r, a in zip(rows, angles):
    vals = r + a * 6
    rotation_orders.append(' '.join(str(v) for v in vals))
text = '\n'.join(rotation_orders) + '\n'
write('rotation_orders.bvh', text)
write_expected('rotation_orders.bvh', text)

six_channels = 'Xposition Yposition Zposition Zrotation Yrotation Xrotation'
six = ('HIERARCHY\n' + root_with_joint('Hips', '5 90 -400', six_channels, 'Spine', '0 10 0', six_channels, '0 7 0') +
       '''MOTION
Frames: 2
Frame Time: 0.0083333
1 80 2 0 0 0 0 10 0 0 0 90
1 80 2 0 90 0 0.5 9.5 0 45 0 0
''')
write('six_channel_nonroot.bvh', six)
write_expected('six_channel_nonroot.bvh', six)

rot_first = ('HIERARCHY\n' +
             root_with_joint('Pelvis', '0 0 0', 'Yrotation Xrotation Zrotation Zposition Xposition Yposition',
                             'Leg', '0 -5 0', 'Yrotation Zrotation Xrotation', '0 -4 1') +
             '''MOTION
Frames: 2
Frame Time: 0.041708
10 20 30 3 1 2 5 6 7
-90 0 45 -3 -1 -2 180 -90 0
''')
write('rotation_before_position.bvh', rot_first)
write_expected('rotation_before_position.bvh', rot_first)

roots = ('HIERARCHY\n' +
         root_with_joint('Actor1', '0 0 0', 'Xposition Yposition Zposition Zrotation Xrotation Yrotation',
                         'Arm1', '1 0 0', 'Zrotation Xrotation Yrotation', '2 0 0') +
         root_with_joint('Actor2', '10 0 0', 'Xposition Yposition Zposition',
                         'Arm2', '0 1 0', 'Zrotation Xrotation Yrotation') +
         '''MOTION
Frames: 2
Frame Time: 0.0333333
0 0 0 90 0 0 0 0 45 10 1 0 0 0 90
1 0 0 0 90 0 0 90 0 20 2 0 30 0 0
''')
write('several_roots.bvh', roots)
write_expected('several_roots.bvh', roots)
write('several_roots_crlf.bvh', roots, '\r\n')
write('several_roots_cr.bvh', roots, '\r')
mixed = roots.split('\n')
mixed_text = ''.join(l + ['\n', '\r\n', '\r'][n % 3] for n, l in enumerate(mixed[:-1]))
write('several_roots_mixed_endings.bvh', mixed_text)

missing = '''hierarchy
root Base
{
\toffset 0 0 0
\tchannels 3 xposition yposition zposition
\tjoint Tip
\t{
\t\toffset 0 2 0
\t\tchannels 1 zrotation
\t}
}
motion
frames: 2
frame time: 0.1
0 0 0 90
1 1 1 -90
'''
write('missing_end_site_lower_case.bvh', missing)
write_expected('missing_end_site_lower_case.bvh', missing)

partial = ('HIERARCHY\n' +
           root_with_joint('Root', '1 2 3', 'Yposition Yrotation', 'Bend', '0 4 0', 'Xrotation Zrotation', '0 1 0') +
           '''MOTION
Frames: 2
Frame Time: 0.05
7 90 30 60
8 -45 0 0
''')
write('partial_channels.bvh', partial)
write_expected('partial_channels.bvh', partial)

# Frames: disagrees with the rows present (more rows, then fewer rows).
write('frames_fewer_declared.bvh', roots.replace('Frames: 2', 'Frames: 1'))
write('frames_more_declared.bvh', roots.replace('Frames: 2', 'Frames: 5'))
# Hostile headers.
write('hostile_huge_frames.bvh', roots.replace('Frames: 2', 'Frames: 4294967295'))
write('hostile_negative_frame_time.bvh', roots.replace('Frame Time: 0.0333333', 'Frame Time: -0.0333'))

#!/usr/bin/env python3
"""Builds assets/neuro/innervation.csv: one row per muscle (wire) of the bundled OpenSim models
(full-body cyclist model, gait2392 subject01, arm26), mapped to its anatomical muscle, nerve and
spinal rami.

Nerve supply and root values are from Gray's Anatomy, 20th ed. (Henry Gray, Anatomy of the
Human Body, 1918; public domain), except where the `basis` column says `rule` (segmental level of
a back-muscle fascicle, a project rule documented in assets/neuro/README.md, not from Gray).

Run from the repository root:  python3 scripts/neuro_innervation_table.py
It fails (exit 1) if any muscle of the three models is not matched by exactly one rule.
"""
import csv
import re
import sys
import xml.etree.ElementTree as ET

MODELS = [
    ("fullbody", "assets/opensim/fullbody/cyclistFullBodyMuscle.osim"),
    ("gait2392", "assets/opensim/gait2392/subject01_simbody.osim"),
    ("arm26", "assets/opensim/arm26/arm26.osim"),
]

BART = "http://www.bartleby.com/107/pages/page{}.html"

def rng(prefix, a, b):
    return [f"{prefix}{k}" for k in range(a, b + 1)]

# --- nerves: (name, roots, evidence, source, url, note) ------------------------------------
N = {}
def nerve(key, name, roots, evidence, source, url="", note=""):
    N[key] = dict(nerve=name, roots=roots, evidence=evidence, source=source, url=url, note=note)

LSP = "Gray 1918, Neurology: The Spinal Nerves, The Lumbosacral Plexus"
SCP = "Gray 1918, Neurology: The Spinal Nerves, The Sacral and Coccygeal Nerves"
BRP = "Gray 1918, Neurology: The Spinal Nerves, The Brachial Plexus"
CEP = "Gray 1918, Neurology: The Spinal Nerves, The Cervical Plexus"
THN = "Gray 1918, Neurology: The Spinal Nerves, The Thoracic Nerves"
PDV = "Gray 1918, Neurology: The Spinal Nerves, The Posterior Divisions"

nerve("femoral", "femoral", ["L2", "L3", "L4"], "retrieved",
      f"{LSP} (p. 955: 'arises from the dorsal divisions of the second, third, and fourth lumbar nerves')",
      BART.format(955))
nerve("obturator", "obturator", ["L2", "L3", "L4"], "retrieved",
      f"{LSP} (p. 953: 'arises from the ventral divisions of the second, third, and fourth lumbar nerves', text retrieved from a copy of Gray p. 953 on Wikipedia; p. 955: its posterior branch supplies Adductor magnus and brevis)",
      BART.format(955))
nerve("sup_gluteal", "superior gluteal", ["L4", "L5", "S1"], "retrieved",
      f"{SCP} (p. 959: 'arises from the dorsal divisions of the fourth and fifth lumbar and first sacral nerves'; supplies Glutaei medius and minimus and Tensor fasciae latae)",
      BART.format(959))
nerve("inf_gluteal", "inferior gluteal", ["L5", "S1", "S2"], "retrieved",
      f"{SCP} (p. 959: 'arises from the dorsal divisions of the fifth lumbar and first and second sacral nerves'; enters Glutaeus maximus)",
      BART.format(959))
nerve("n_piriformis", "nerve to piriformis", ["S1", "S2"], "retrieved",
      f"{SCP} (p. 959: 'dorsal division of the second sacral nerve, or the dorsal divisions of the first and second sacral nerves')",
      BART.format(959), "Gray: S2 alone or S1 and S2; both listed")
nerve("n_quadfem", "nerve to quadratus femoris", ["L4", "L5", "S1"], "retrieved",
      f"{SCP} (p. 957: ventral divisions of the fourth and fifth lumbar and first sacral nerves; text retrieved from a copy of Gray p. 957 on Wikipedia)",
      BART.format(957))
nerve("n_gemelli", "nerve to quadratus femoris; nerve to obturator internus", ["L4", "L5", "S1", "S2"], "recalled",
      f"{SCP} (p. 957: nerve to Quadratus femoris and Gemellus inferior L4, L5, S1 [retrieved copy]; nerve to Obturator internus and Gemellus superior L5, S1, S2 [recalled])",
      BART.format(957), "one wire lumps both gemelli: union of the two nerves' roots")
nerve("tibial", "tibial (sciatic, tibial portion)", ["L4", "L5", "S1", "S2", "S3"], "recalled",
      f"{SCP} (tibial nerve from the ventral divisions of the fourth and fifth lumbar and first, second and third sacral nerves; sciatic branches to the hamstrings arise from its tibial portion)",
      "", "root values of the whole tibial nerve; muscle-level segments (e.g. triceps surae S1-S2) are not given by Gray 1918")
nerve("peroneal", "common peroneal", ["L4", "L5", "S1", "S2"], "retrieved",
      f"{SCP} (common peroneal nerve 'derived from the dorsal branches of the fourth and fifth lumbar and the first and second sacral nerves'; text retrieved from copies of Gray on Wikipedia mirrors)",
      "", "root values of the whole common peroneal nerve")
nerve("deep_peroneal", "deep peroneal (from common peroneal)", ["L4", "L5", "S1", "S2"], "retrieved",
      f"{SCP} (roots of the common peroneal nerve, of which the deep peroneal is a terminal branch)",
      "", "Gray gives roots for the common peroneal only")
nerve("sup_peroneal", "superficial peroneal (from common peroneal)", ["L4", "L5", "S1", "S2"], "retrieved",
      f"{SCP} (roots of the common peroneal nerve, of which the superficial peroneal is a terminal branch)",
      "", "Gray gives roots for the common peroneal only")
nerve("psoas", "lumbar plexus (direct branches)", ["L2", "L3"], "recalled",
      "Gray 1918, Myology: The Iliac Region, pp. 467-468 (Nerves: Psoas major supplied by branches of the second and third lumbar nerves)",
      BART.format(467), "later texts often give L1-L3; L1 not listed (Gray 1918)")
nerve("long_thoracic", "long thoracic", ["C5", "C6", "C7"], "retrieved",
      f"{BRP} (p. 933: 'arises by three roots from the fifth, sixth, and seventh cervical nerves'; supplies Serratus anterior, filaments to each digitation)",
      BART.format(933), "Gray: the root from C7 may be absent")
nerve("thoracodorsal", "thoracodorsal", ["C5", "C6", "C7"], "retrieved",
      f"{BRP} (p. 933 table of infraclavicular branches: Thoracodorsal 5, 6, 7 C)",
      BART.format(933), "later texts often give C6-C8")
nerve("axillary", "axillary", ["C5", "C6"], "retrieved",
      f"{BRP} (p. 933 table: Axillary 5, 6 C; the end of the table was retrieved from a copy of Gray's table on imaios.com)",
      BART.format(933))
nerve("suprascapular", "suprascapular", ["C5", "C6"], "recalled",
      f"{BRP} (pp. 932-933: from the trunk formed by the union of the fifth and sixth cervical nerves; supplies Supraspinatus and Infraspinatus)",
      BART.format(933))
nerve("subscapular", "upper and lower subscapular", ["C5", "C6"], "retrieved",
      f"{BRP} (p. 933 table: Upper subscapular 5, 6 C; Lower subscapular 5, 6 C)",
      BART.format(933))
nerve("lower_subscapular", "lower subscapular", ["C5", "C6"], "retrieved",
      f"{BRP} (p. 933 table: Lower subscapular 5, 6 C; supplies Teres major)",
      BART.format(933))
nerve("lat_pectoral", "lateral anterior thoracic", ["C5", "C6", "C7"], "retrieved",
      f"{BRP} (p. 933 table: Lateral anterior thoracic 5, 6, 7 C)",
      BART.format(933))
nerve("both_pectoral", "lateral and medial anterior thoracic", ["C5", "C6", "C7", "C8", "T1"], "retrieved",
      f"{BRP} (p. 933 table: Lateral anterior thoracic 5, 6, 7 C; Medial anterior thoracic 8 C, 1 T)",
      BART.format(933), "sternocostal part: both anterior thoracic nerves (union of roots)")
nerve("musculocutaneous", "musculocutaneous", ["C5", "C6", "C7"], "retrieved",
      f"{BRP} (p. 933 table: Musculocutaneous 5, 6, 7 C)",
      BART.format(933), "root values of the whole nerve; later texts give C5-C6 for biceps")
nerve("radial", "radial", ["C6", "C7", "C8", "T1"], "retrieved",
      f"{BRP} (p. 933 table: Radial 6, 7, 8 C, 1 T; the end of the table was retrieved from a copy of Gray's table on imaios.com)",
      BART.format(933), "root values of the whole nerve; later texts give C5-T1 for the radial nerve")
nerve("scaleni", "branches of the cervical nerves", ["C5", "C6", "C7", "C8"], "retrieved",
      f"{BRP} (p. 933: 'The branches for the Longus colli and Scaleni arise from the lower four cervical nerves')",
      BART.format(933), "Gray's cervical plexus also sends branches from C3-C4 to Scalenus medius and C2-C4 to Longus colli (not listed here)")
nerve("sternomastoid", "accessory (CN XI) and cervical plexus", ["C2"], "recalled",
      f"Gray 1918, Myology: The Lateral Cervical Muscles (Nerves: accessory nerve and branches from the anterior division of the second cervical nerve); {CEP}",
      "", "the accessory nerve is a cranial nerve, not a spinal ramus: only C2 is a ramus here")
nerve("trapezius", "accessory (CN XI) and cervical plexus", ["C3", "C4"], "recalled",
      f"Gray 1918, Myology: Muscles Connecting the Upper Extremity to the Vertebral Column (Nerves: accessory nerve and branches from the third and fourth cervical nerves); {CEP}",
      "", "the accessory nerve is a cranial nerve, not a spinal ramus: only C3, C4 are rami here")
nerve("levator_scap", "cervical plexus and dorsal scapular", ["C3", "C4", "C5"], "recalled",
      f"Gray 1918, Myology: Muscles Connecting the Upper Extremity to the Vertebral Column (Nerves: Levator scapulae by the third and fourth cervical nerves and frequently by the dorsal scapular); {BRP} (dorsal scapular from C5)",
      "", "C5 through the dorsal scapular nerve ('frequently')")
LOW_IC = rng("T", 7, 12)
nerve("low_intercostal", "lower intercostal and subcostal", LOW_IC, "recalled",
      f"Gray 1918, Myology: The Muscles of the Abdomen (Nerves: the abdominal muscles are supplied by the lower intercostal nerves); {THN} (lower intercostal nerves 7-11 and the subcostal 12 supply the abdominal muscles)",
      "", "no per-slip segment given by Gray: every strand gets T7-T12")
nerve("low_intercostal_l1", "lower intercostal, subcostal, iliohypogastric and ilioinguinal", LOW_IC + ["L1"], "recalled",
      f"Gray 1918, Myology: The Muscles of the Abdomen (Nerves: lower intercostal nerves; Obliquus internus and Transversus also from the iliohypogastric and sometimes the ilioinguinal); {LSP} (iliohypogastric and ilioinguinal from L1)",
      "", "no per-slip segment given by Gray: every strand gets T7-T12 and L1")
nerve("quadratus_lumborum", "subcostal and lumbar plexus (direct branches)", ["T12", "L1", "L2"], "recalled",
      f"Gray 1918, Myology: The Muscles of the Abdomen (Nerves: Quadratus lumborum receives twigs from the last thoracic and upper lumbar nerves); {THN} (subcostal nerve gives a branch to Quadratus lumborum, retrieved from a copy on Wikipedia); {LSP}",
      "", "Gray: upper lumbar nerves read as L1-L2 (sometimes also L3-L4); no per-fascicle segment")

# --- dorsal-rami entries (back muscles) -----------------------------------------------------
def dorsal(source_note):
    return f"{PDV} ({source_note})"

# rule -> list of (regex, anatomical muscle, nerve key or dict, division, basis, note)
RULES = []
def rule(pattern, anatomy, nerve_key=None, division="ventral", basis="nerve", note="", **override):
    RULES.append((re.compile(pattern), anatomy, nerve_key, division, basis, note, override))

def seg_rule(pattern, anatomy, seg_fn, source, note):
    """Back-muscle fascicle: dorsal ramus of one segment computed from the name."""
    RULES.append((re.compile(pattern), anatomy, ("seg", seg_fn, source), "dorsal", "rule", note, {}))

# lower limb: full-body (Rajagopal-style names) and gait2392 names
rule(r"^(addbrev|add_brev)_[rl]$", "adductor brevis", "obturator")
rule(r"^(addlong|add_long)_[rl]$", "adductor longus", "obturator")
rule(r"^(addmagDist|addmagMid|addmagProx|add_mag1|add_mag2)_[rl]$", "adductor magnus", "obturator",
     note="adductor (obturator) part of adductor magnus")
rule(r"^(addmagIsch|add_mag3)_[rl]$", "adductor magnus (ischiocondylar part)", None,
     note="Gray: Adductor magnus is supplied by the obturator nerve with an additional branch from the sciatic; this wire (ischial origin) is taken as the part receiving the sciatic (tibial portion) branch: union of both nerves' roots",
     nerve="obturator; sciatic (tibial portion)", roots=["L2", "L3", "L4", "L5", "S1", "S2", "S3"],
     evidence="recalled", source=f"Gray 1918, Myology: The Muscles of the Thigh, Medial Femoral (Nerves); {LSP} (p. 955); {SCP}",
     url=BART.format(955))
rule(r"^(bflh140|bifemlh)_[rl]$", "biceps femoris (long head)", "tibial")
rule(r"^(bfsh140|bifemsh)_[rl]$", "biceps femoris (short head)", "peroneal",
     note="Gray: the nerve to the short head comes from the common peroneal part of the sciatic")
rule(r"^(edl|ext_dig)_[rl]$", "extensor digitorum longus", "deep_peroneal")
rule(r"^(ehl|ext_hal)_[rl]$", "extensor hallucis longus", "deep_peroneal")
rule(r"^per_tert_[rl]$", "peronaeus tertius", "deep_peroneal")
rule(r"^(tibant|tib_ant)_[rl]$", "tibialis anterior", "deep_peroneal")
rule(r"^(perbrev|per_brev)_[rl]$", "peronaeus brevis", "sup_peroneal")
rule(r"^(perlong|per_long)_[rl]$", "peronaeus longus", "sup_peroneal")
rule(r"^(fdl|flex_dig)_[rl]$", "flexor digitorum longus", "tibial")
rule(r"^(fhl|flex_hal)_[rl]$", "flexor hallucis longus", "tibial")
rule(r"^(tibpost|tib_post)_[rl]$", "tibialis posterior", "tibial")
rule(r"^(gaslat140|lat_gas)_[rl]$", "gastrocnemius (lateral head)", "tibial")
rule(r"^(gasmed|med_gas)_[rl]$", "gastrocnemius (medial head)", "tibial")
rule(r"^soleus_[rl]$", "soleus", "tibial")
rule(r"^(glmax|glut_max)[123]_[rl]$", "gluteus maximus", "inf_gluteal")
rule(r"^(glmed|glut_med)[123]_[rl]$", "gluteus medius", "sup_gluteal")
rule(r"^(glmin|glut_min)[123]_[rl]$", "gluteus minimus", "sup_gluteal")
rule(r"^tfl_[rl]$", "tensor fasciae latae", "sup_gluteal")
rule(r"^grac_[rl]$", "gracilis", "obturator")
rule(r"^iliacus_[rl]$", "iliacus", "femoral")
rule(r"^psoas_[rl]$", "psoas major", "psoas", basis="muscle")
rule(r"^(piri|peri)_[rl]$", "piriformis", "n_piriformis", basis="muscle")
rule(r"^quad_fem_[rl]$", "quadratus femoris", "n_quadfem", basis="muscle")
rule(r"^gem_[rl]$", "gemelli (superior and inferior)", "n_gemelli", basis="muscle")
rule(r"^(recfem|rect_fem)_[rl]$", "rectus femoris", "femoral")
rule(r"^(vasint|vas_int)_[rl]$", "vastus intermedius", "femoral")
rule(r"^(vaslat140|vas_lat)_[rl]$", "vastus lateralis", "femoral")
rule(r"^(vasmed|vas_med)_[rl]$", "vastus medialis", "femoral")
rule(r"^(sart|sar)_[rl]$", "sartorius", "femoral")
rule(r"^pect_[rl]$", "pectineus", "femoral",
     note="Gray p. 955: the accessory obturator nerve (L3-L4, present in about 29 per cent) also supplies Pectineus")
rule(r"^(semimem)_[rl]$", "semimembranosus", "tibial")
rule(r"^(semiten)_[rl]$", "semitendinosus", "tibial")

# trunk, gait2392 lumped wires
rule(r"^ercspn_[rl]$", "erector spinae (sacrospinalis), lumped", None, division="dorsal",
     note="one wire for the whole lumbar and thoracic erector spinae: dorsal rami T1-L5",
     nerve="dorsal rami (lateral branches)", roots=rng("T", 1, 12) + rng("L", 1, 5), evidence="recalled",
     source=dorsal("lateral branches of the posterior divisions of the thoracic and lumbar nerves supply Sacrospinalis"))
rule(r"^intobl_[rl]$", "obliquus internus abdominis", "low_intercostal_l1")
rule(r"^extobl_[rl]$", "obliquus externus abdominis", "low_intercostal")

# trunk, full-body model
rule(r"^Ps_L\d(_L\d_IVD|_TP|_VB)_[rl]$", "psoas major (fascicle)", "psoas", basis="muscle",
     note="fascicle of psoas major; Gray gives no per-fascicle segment")
rule(r"^rect_abd_[rl]$", "rectus abdominis", "low_intercostal")
rule(r"^E0_R\d+_[rl]$", "obliquus externus abdominis (costal slip)", "low_intercostal")
rule(r"^IO\d_[rl]$", "obliquus internus abdominis (strand)", "low_intercostal_l1")
rule(r"^TR\d_[rl]$", "transversus abdominis (strand)", "low_intercostal_l1")
rule(r"^QL_(post|mid|ant)_.*_[rl]$", "quadratus lumborum (fascicle)", "quadratus_lumborum", basis="muscle")
rule(r"^LD_(L\d|T\d+|R\d+|Il)_[rl]$", "latissimus dorsi (strand)", "thoracodorsal")
rule(r"^SerrAnt\d_\d_[RL]$", "serratus anterior (digitation)", "long_thoracic")

def level(tok):
    return tok.upper()

LUMBAR_SRC = dorsal("medial branches of the posterior divisions of the lumbar nerves supply Multifidus; lateral branches supply Sacrospinalis")
THOR_SRC = dorsal("posterior divisions of the thoracic nerves supply Multifidus, Longissimus dorsi and Iliocostalis")
CERV_SRC = dorsal("medial branches of the posterior divisions of the cervical nerves supply Semispinales, Multifidus")
seg_rule(r"^MF_m(\d)(s|t_\d|_laminar)?_[rl]$", "multifidus (lumbar fascicle)",
         lambda m: f"L{m.group(1)}", LUMBAR_SRC,
         "segment = vertebra of the fascicle's spinous/laminar attachment (MF_mK from LK), after Macintosh & Bogduk 1986 (not Gray)")
seg_rule(r"^LTpL_L(\d)_[rl]$", "longissimus thoracis pars lumborum (fascicle)",
         lambda m: f"L{m.group(1)}", LUMBAR_SRC,
         "segment = lumbar vertebra of the fascicle's attachment, after Bogduk (not Gray)")
seg_rule(r"^IL_L(\d)_[rl]$", "iliocostalis lumborum pars lumborum (fascicle)",
         lambda m: f"L{m.group(1)}", LUMBAR_SRC,
         "segment = lumbar vertebra of the fascicle's attachment, after Bogduk (not Gray)")
seg_rule(r"^IL_R(\d+)_[rl]$", "iliocostalis lumborum pars thoracis (fascicle to rib)",
         lambda m: f"T{m.group(1)}", THOR_SRC,
         "segment = thoracic segment of the rib of cranial attachment (project rule, not Gray)")
seg_rule(r"^LTpT_[TR](\d+)_[rl]$", "longissimus thoracis pars thoracis (fascicle)",
         lambda m: f"T{m.group(1)}", THOR_SRC,
         "segment = thoracic vertebra or rib of cranial attachment (project rule, not Gray)")
seg_rule(r"^multifidus_[LT]\d+_([TC])(\d+)(_L)?$", "multifidus (thoracic fascicle)",
         lambda m: f"{m.group(1)}{m.group(2)}", THOR_SRC,
         "segment = vertebra of cranial (spinous) attachment, the second level in the name (project rule after Macintosh & Bogduk, not Gray)")
seg_rule(r"^(sup|deep)mult-T\d-([CT])(\d)(_L)?$", "multifidus (cervical fascicle)",
         lambda m: f"{m.group(2)}{m.group(3)}", CERV_SRC,
         "segment = vertebra of cranial (spinous) attachment, the last level in the name (project rule, not Gray)")

# neck and shoulder girdle, full-body model (right side unsuffixed, left side '_L')
S = r"(_L)?$"
rule(r"^stern_mast" + S, "sternocleidomastoid (sternal head)", "sternomastoid", basis="muscle")
rule(r"^cleid_mast" + S, "sternocleidomastoid (clavicular head, mastoid part)", "sternomastoid", basis="muscle")
rule(r"^cleid_occ" + S, "sternocleidomastoid (clavicular head, occipital part)", "sternomastoid", basis="muscle")
rule(r"^scalenus_ant" + S, "scalenus anterior", "scaleni", basis="muscle")
rule(r"^scalenus_med" + S, "scalenus medius", "scaleni", basis="muscle")
rule(r"^scalenus_post" + S, "scalenus posterior", "scaleni", basis="muscle")
rule(r"^long_col_c[15]thx" + S, "longus colli", "scaleni", basis="muscle")
rule(r"^trap_(cl|acr_scap|acr_T\d|inf_T\d+)" + S, "trapezius (strand)", "trapezius", basis="muscle")
rule(r"^levator_scap" + S, "levator scapulae", "levator_scap", basis="muscle")
rule(r"^splen_cap_skl_T\d" + S, "splenius capitis", None, division="dorsal", basis="muscle",
     note="Gray: 'middle and lower cervical' read as C3-C8",
     nerve="dorsal rami (lateral branches)", roots=rng("C", 3, 8), evidence="recalled",
     source=dorsal("lateral branches of the posterior divisions of the middle and lower cervical nerves supply Splenius"))
rule(r"^splen_cerv_c3_T\d" + S, "splenius cervicis", None, division="dorsal", basis="muscle",
     note="Gray: 'middle and lower cervical' read as C3-C8",
     nerve="dorsal rami (lateral branches)", roots=rng("C", 3, 8), evidence="recalled",
     source=dorsal("lateral branches of the posterior divisions of the middle and lower cervical nerves supply Splenius"))
rule(r"^semi_cap_sklthx" + S, "semispinalis capitis", None, division="dorsal", basis="muscle",
     note="C1 (suboccipital) and C2 (greater occipital) posterior divisions, and medial branches of C3-C5",
     nerve="dorsal rami (suboccipital, greater occipital, medial branches)", roots=rng("C", 1, 5), evidence="recalled",
     source=dorsal("suboccipital and greater occipital nerves and medial branches of the third to fifth cervical posterior divisions supply Semispinalis capitis"))
rule(r"^semi_cerv_c3thx" + S, "semispinalis cervicis", None, division="dorsal", basis="muscle",
     nerve="dorsal rami (medial branches)", roots=rng("C", 3, 8), evidence="recalled",
     source=dorsal("medial branches of the posterior divisions of the third to eighth cervical nerves supply Semispinalis cervicis"))
rule(r"^longissi_cerv_c4thx" + S, "longissimus cervicis", None, division="dorsal", basis="rule",
     note="Gray names the cervical posterior divisions (lateral branches) without levels; C4-C8 taken from the strand's cranial level (C4, from the name) to the last cervical (project rule)",
     nerve="dorsal rami (lateral branches)", roots=rng("C", 4, 8), evidence="recalled",
     source=dorsal("lateral branches of the posterior divisions of the cervical nerves supply Longissimus and Iliocostalis"))
rule(r"^iliocost_cerv_c5rib" + S, "iliocostalis cervicis", None, division="dorsal", basis="rule",
     note="Gray names the cervical posterior divisions (lateral branches) without levels; C5-C8 taken from the strand's cranial level (C5, from the name) to the last cervical (project rule)",
     nerve="dorsal rami (lateral branches)", roots=rng("C", 5, 8), evidence="recalled",
     source=dorsal("lateral branches of the posterior divisions of the cervical nerves supply Longissimus and Iliocostalis"))

# shoulder and arm: full-body (right unsuffixed or _r, left _l) and arm26 (right, unsuffixed)
A = r"(_[rl])?$"
rule(r"^DELT[123]" + A, "deltoid", "axillary")
rule(r"^SUPSP" + A, "supraspinatus", "suprascapular")
rule(r"^INFSP" + A, "infraspinatus", "suprascapular")
rule(r"^SUBSC" + A, "subscapularis", "subscapular")
rule(r"^TMIN" + A, "teres minor", "axillary")
rule(r"^TMAJ" + A, "teres major", "lower_subscapular")
rule(r"^PECM1" + A, "pectoralis major (clavicular part)", "lat_pectoral")
rule(r"^PECM[23]" + A, "pectoralis major (sternocostal part)", "both_pectoral")
rule(r"^CORB" + A, "coracobrachialis", "musculocutaneous",
     note="Gray: the branch to Coracobrachialis is derived from the seventh cervical nerve (recalled); roots of the whole nerve listed")
rule(r"^BIClong" + A, "biceps brachii (long head)", "musculocutaneous")
rule(r"^BICshort" + A, "biceps brachii (short head)", "musculocutaneous")
rule(r"^BRA" + A, "brachialis", "musculocutaneous",
     note="Gray: Brachialis usually receives an additional filament from the radial nerve (not listed)")
rule(r"^TRIlong" + A, "triceps brachii (long head)", "radial")
rule(r"^TRIlat" + A, "triceps brachii (lateral head)", "radial")
rule(r"^TRImed" + A, "triceps brachii (medial head)", "radial")
rule(r"^ANC" + A, "anconeus", "radial")
rule(r"^SUP_[rl]$", "supinator", "radial", note="deep branch of the radial nerve")
rule(r"^BRD" + A, "brachioradialis", "radial")


def side_of(model, name):
    if re.search(r"_[lL]$", name):
        return "l"
    if re.search(r"_[rR]$", name):
        return "r"
    # unsuffixed: arm26 is a right arm; the full-body model's unsuffixed neck and shoulder
    # muscles attach to right-side bodies (scapula_R, humerus_r, clavicle_R, rib*_R) or
    # have z > 0 (OpenSim: +z is right), checked by this script below.
    return "r"


def muscles(path):
    root = ET.parse(path).getroot()
    out = []
    for fs in root.iter("ForceSet"):
        for objs in fs.findall("objects"):
            for el in objs:
                if el.tag.endswith("Muscle"):
                    zs = []
                    for pp in el.iter():
                        if pp.tag in ("PathPoint", "ConditionalPathPoint", "MovingPathPoint"):
                            loc = pp.find("location")
                            frame = pp.find("socket_parent_frame")
                            frame = frame.text if frame is not None else ""
                            if loc is not None:
                                zs.append((frame, float(loc.text.split()[2])))
                    out.append((el.get("name"), el.tag, zs))
    return out


def check_unsuffixed_side(name, zs):
    frames = " ".join(f for f, _ in zs)
    if re.search(r"_(L|l)\b", frames.replace("/", " ")):
        return False
    return any(z > 1e-3 for _, z in zs) or re.search(r"_(R|r)\b", frames.replace("/", " "))


FIELDS = ["model", "muscle", "side", "anatomical_muscle", "nerve", "division", "roots", "basis",
          "evidence", "source", "url", "note"]


def main():
    rows, problems = [], []
    counts = {}
    for model, path in MODELS:
        ms = muscles(path)
        counts[model] = (len(ms), sorted(set(t for _, t, _ in ms)))
        for name, _tag, zs in ms:
            hits = [r for r in RULES if r[0].match(name)]
            if len(hits) != 1:
                problems.append(f"{model}:{name}: {len(hits)} rules match")
                continue
            rx, anatomy, nk, division, basis, note, ov = hits[0]
            side = side_of(model, name)
            if not re.search(r"_[rRlL]$", name) and model == "fullbody" and not check_unsuffixed_side(name, zs):
                problems.append(f"{model}:{name}: unsuffixed muscle not on the right side")
            if isinstance(nk, tuple) and nk[0] == "seg":
                _, fn, src = nk
                seg = fn(rx.match(name))
                d = dict(nerve="dorsal ramus", roots=[seg], evidence="rule", source=src, url="", note="")
            elif nk is None:
                d = dict(nerve=ov["nerve"], roots=ov["roots"], evidence=ov["evidence"],
                         source=ov["source"], url=ov.get("url", ""), note="")
            else:
                d = dict(N[nk])
            notes = [n for n in (d.get("note", ""), note) if n]
            rows.append(dict(model=model, muscle=name, side=side, anatomical_muscle=anatomy,
                             nerve=d["nerve"], division=division, roots=";".join(d["roots"]),
                             basis=basis, evidence=d["evidence"], source=d["source"],
                             url=d["url"], note="; ".join(notes)))
    if problems:
        print("\n".join(problems), file=sys.stderr)
        sys.exit(1)
    with open("assets/neuro/innervation.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    for model, (n, tags) in counts.items():
        print(f"{model}: {n} muscles ({', '.join(tags)})")
    print(f"rows: {len(rows)}")


if __name__ == "__main__":
    main()

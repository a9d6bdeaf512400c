#!/usr/bin/env python3
"""Writes the malformed BVH catalogue in this folder and EXPECTED.tsv.

Each case is a small edit of one valid 2-joint file (BASE, 9 channels, 2 frames). The expected
code, location (LINE:COL, 1-based, columns in bytes) and message substring were worked out by
hand from the edit; tests/engine/bvh_reader_test.cc checks every row exactly. Run it from any
directory: python3 tests/data/bad/make_fixtures.py
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))

# Line numbers:  1 HIERARCHY, 2 ROOT Hips, 3 {, 4 OFFSET, 5 CHANNELS 6, 6 JOINT Chest, 7 {,
# 8 OFFSET, 9 CHANNELS 3, 10 End Site, 11 {, 12 OFFSET, 13 }, 14 }, 15 }, 16 MOTION,
# 17 Frames: 2, 18 Frame Time: 0.0333333, 19 row 0, 20 row 1.
BASE = (
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT Chest\n"
    "\t{\n"
    "\t\tOFFSET 0 5 0\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 5 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "0 90 0 0 0 0 1 2 3\n"
    "0 91 0 1 0 0 2 3 4\n"
)
ROW0 = "0 90 0 0 0 0 1 2 3\n"
ROW1 = "0 91 0 1 0 0 2 3 4\n"
HEADER = BASE[: BASE.index(ROW0)]


def sub(old, new, count=1):
    assert BASE.count(old) >= 1, old
    return BASE.replace(old, new, count)


def nested(depth):
    s = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
    for i in range(1, depth + 1):
        s += "JOINT J%d\n{\nOFFSET 0 1 0\n" % i
    return s


CASES = [
    # name, bytes or str, code, "LINE:COL", message substring
    ("empty", "", "invalid", "1:1", "expected 'HIERARCHY', found end of input"),
    ("whitespace_only", "  \n\n\t ", "invalid", "3:3", "expected 'HIERARCHY', found end of input"),
    ("binary_garbage", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", "invalid", "1:1",
     "expected 'HIERARCHY', found '\\x89PNG'"),
    ("missing_hierarchy", BASE[len("HIERARCHY\n"):], "invalid", "1:1",
     "expected 'HIERARCHY', found 'ROOT'"),
    ("truncated_header", BASE[: BASE.index("\t\tCHANNELS 3")], "invalid", "9:1",
     "expected 'CHANNELS', 'JOINT', 'End Site' or '}' in joint 'Chest', found end of input"),
    ("truncated_in_offset", BASE[: BASE.index("OFFSET 0 5 0") + len("OFFSET 0 5")], "invalid",
     "8:13", "expected a number for the OFFSET's z, found end of input"),
    ("truncated_after_motion", BASE[: BASE.index("Frames:")], "invalid", "17:1",
     "expected 'Frames:', found end of input"),
    ("missing_brace", sub("ROOT Hips\n{\n", "ROOT Hips\n"), "invalid", "3:2",
     "expected '{' after joint name, found 'OFFSET'"),
    ("missing_closing_brace", sub("\t}\n}\nMOTION", "\t}\nMOTION"), "invalid", "15:1",
     "expected 'JOINT', 'End Site' or '}' in joint 'Hips', found 'MOTION'"),
    ("extra_closing_brace", sub("}\nMOTION", "}\n}\nMOTION"), "invalid", "16:1",
     "expected 'ROOT' or 'MOTION', found '}'"),
    ("missing_joint_name", sub("ROOT Hips", "ROOT"), "invalid", "3:1",
     "expected a joint name after ROOT, found '{'"),
    ("joint_name_with_tab", sub("JOINT Chest", "JOINT Left\tChest"), "invalid", "6:12",
     "joint name contains the control byte"),
    ("missing_offset", sub("\t\tOFFSET 0 5 0\n\t\tCHANNELS", "\t\tCHANNELS"), "invalid", "8:3",
     "expected 'OFFSET' in joint 'Chest', found 'CHANNELS'"),
    ("offset_two_values", sub("\t\tOFFSET 0 5 0\n\t\tCHANNELS", "\t\tOFFSET 0 5\n\t\tCHANNELS"),
     "invalid", "9:3", "expected a number for the OFFSET's z, found 'CHANNELS'"),
    ("offset_not_number", sub("\tOFFSET 0 0 0", "\tOFFSET 0 abc 0"), "invalid", "4:11",
     "expected a number for the OFFSET's y, found 'abc'"),
    ("offset_nan", sub("\tOFFSET 0 0 0", "\tOFFSET 0 0 NaN"), "invalid", "4:13",
     "found 'NaN' (NaN and infinity are not allowed)"),
    ("bad_channel_name", sub("CHANNELS 3 Zrotation", "CHANNELS 3 Zrotaton"), "invalid", "9:14",
     "expected channel name 1 of 3 (Xposition, Yposition, Zposition, Xrotation, Yrotation or "
     "Zrotation), found 'Zrotaton'"),
    ("channel_count_mismatch_fewer_names",
     sub("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation"),
     "invalid", "10:3", "expected channel name 3 of 3"),
    ("channel_count_mismatch_more_names", sub("CHANNELS 3 Zrotation", "CHANNELS 2 Zrotation"),
     "invalid", "9:34",
     "expected 'JOINT', 'End Site' or '}' in joint 'Chest', found 'Yrotation' (more channel "
     "names than CHANNELS declares?)"),
    ("channels_7", sub("CHANNELS 3 Zrotation Xrotation Yrotation",
                       "CHANNELS 7 Zrotation Xrotation Yrotation Xposition Yposition Zposition "
                       "Xrotation"), "invalid", "9:12",
     "expected a channel count from 0 to 6, found '7'"),
    ("channels_negative", sub("CHANNELS 3 Zrotation", "CHANNELS -3 Zrotation"), "invalid", "9:12",
     "expected a channel count from 0 to 6, found '-3'"),
    ("channels_count_missing", sub("CHANNELS 3 Zrotation", "CHANNELS Zrotation"), "invalid",
     "9:12", "expected a channel count from 0 to 6, found 'Zrotation'"),
    ("duplicate_channel", sub("CHANNELS 3 Zrotation Xrotation Yrotation",
                              "CHANNELS 3 Zrotation Xrotation zrotation"), "invalid", "9:34",
     "duplicate channel Zrotation in joint 'Chest'"),
    ("duplicate_channels_line", sub("\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n",
                                    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
                                    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"),
     "invalid", "10:3", "expected 'JOINT', 'End Site' or '}' in joint 'Chest', found 'CHANNELS'"),
    ("channels_after_child", sub("\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
                                 "Yrotation\n\tJOINT Chest\n", "\tJOINT Chest\n")
     .replace("\t}\n}\n", "\t}\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
              "Yrotation\n}\n"), "invalid", "14:2",
     "expected 'JOINT', 'End Site' or '}' in joint 'Hips', found 'CHANNELS'"),
    ("end_site_without_offset", sub("\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}", "\t\t{\n\t\t}"), "invalid",
     "12:3", "expected 'OFFSET' in the End Site of joint 'Chest', found '}'"),
    ("end_site_with_channels", sub("\t\t\tOFFSET 0 5 0\n", "\t\t\tOFFSET 0 5 0\n"
                                   "\t\t\tCHANNELS 1 Xrotation\n"), "invalid", "13:4",
     "expected '}' closing the End Site of joint 'Chest', found 'CHANNELS'"),
    ("end_without_site", sub("End Site", "End"), "invalid", "11:3", "expected 'Site' after 'End', found '{'"),
    ("end_site_missing_brace", sub("\t\tEnd Site\n\t\t{\n", "\t\tEnd Site\n"), "invalid", "11:4",
     "expected '{' after 'End Site', found 'OFFSET'"),
    ("duplicate_joint_name", sub("JOINT Chest", "JOINT Hips"), "invalid", "6:8",
     "duplicate joint name 'Hips' (first at line 2)"),
    ("root_inside_joint", sub("JOINT Chest", "ROOT Chest"), "invalid", "6:2",
     "expected 'JOINT', 'End Site' or '}' in joint 'Hips', found 'ROOT'"),
    ("missing_motion", BASE[: BASE.index("MOTION")], "invalid", "16:1",
     "expected 'ROOT' or 'MOTION', found end of input"),
    ("motion_without_root", "HIERARCHY\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n", "invalid", "2:1",
     "expected 'ROOT', found 'MOTION'"),
    ("no_channels_at_all", sub("\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
                               "Yrotation\n", "\tCHANNELS 0\n")
     .replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 0"), "invalid", "16:1",
     "expected at least one channel in the hierarchy before MOTION"),
    ("missing_frames", sub("Frames: 2\n", ""), "invalid", "17:1",
     "expected 'Frames:', found 'Frame'"),
    ("frames_misspelled", sub("Frames: 2", "Frame: 2"), "invalid", "17:1",
     "expected 'Frames:', found 'Frame:'"),
    ("frames_not_number", sub("Frames: 2", "Frames: two"), "invalid", "17:9",
     "expected a frame count (a non-negative integer) after 'Frames:', found 'two'"),
    ("frames_negative", sub("Frames: 2", "Frames: -2"), "invalid", "17:9",
     "expected a frame count (a non-negative integer) after 'Frames:', found '-2'"),
    ("frames_fractional", sub("Frames: 2", "Frames: 2.0"), "invalid", "17:9",
     "expected a frame count (a non-negative integer) after 'Frames:', found '2.0'"),
    ("frames_zero", sub("Frames: 2", "Frames: 0"), "invalid", "17:9",
     "expected at least one frame, found 'Frames: 0'"),
    ("missing_frame_time", sub("Frame Time: 0.0333333\n", ""), "invalid", "18:1",
     "expected 'Frame Time:', found '0'"),
    ("frame_time_missing_value", sub("Frame Time: 0.0333333", "Frame Time:"), "invalid", "19:1",
     "expected a frame time > 0 seconds, found '0'"),
    ("frame_time_negative", sub("0.0333333", "-0.0333333"), "invalid", "18:13",
     "expected a frame time > 0 seconds, found '-0.0333333'"),
    ("frame_time_zero", sub("0.0333333", "0"), "invalid", "18:13",
     "expected a frame time > 0 seconds, found '0'"),
    ("frame_time_nan", sub("0.0333333", "nan"), "invalid", "18:13",
     "found 'nan' (NaN and infinity are not allowed)"),
    ("frame_time_inf", sub("0.0333333", "+inf"), "invalid", "18:13",
     "found '+inf' (NaN and infinity are not allowed)"),
    ("data_on_frame_time_line", sub("0.0333333\n", "0.0333333 "), "invalid", "18:23",
     "expected frame 0 on the line after 'Frame Time:', found '0'"),
    ("frames_more_than_rows", sub("Frames: 2", "Frames: 3"), "invalid", "21:1",
     "Frames: says 3 but the data has 2 rows"),
    ("frames_less_than_rows", sub("Frames: 2", "Frames: 1"), "invalid", "20:1",
     "Frames: says 1 but the data has 2 rows"),
    ("no_data_rows", HEADER, "invalid", "19:1", "Frames: says 2 but the data has 0 rows"),
    ("truncated_row", BASE[:-len(" 3 4\n")], "invalid", "20:15",
     "frame 1 has 7 values, expected 9"),
    ("too_few_values", sub(ROW1, "0 91 0 1 0 0 2 3\n"), "invalid", "20:17",
     "frame 1 has 8 values, expected 9"),
    ("too_many_values", sub(ROW0, "0 90 0 0 0 0 1 2 3 4\n"), "invalid", "19:20",
     "frame 0 has 10 values, expected 9"),
    ("too_many_values_last_row", sub(ROW1, "0 91 0 1 0 0 2 3 4 5 6\n"), "invalid", "20:20",
     "frame 1 has 11 values, expected 9"),
    ("two_rows_on_one_line", sub(ROW0 + ROW1, ROW0.strip() + " " + ROW1), "invalid", "19:20",
     "two frames on one line: frame 0 is followed by 9 more values on its line"),
    ("row_split_across_lines", sub(ROW0, "0 90 0 0 0\n0 1 2 3\n"), "invalid", "19:11",
     "frame 0 has 5 values, expected 9"),
    ("nan_value", sub(ROW0, "0 90 0 nan 0 0 1 2 3\n"), "invalid", "19:8",
     "expected a number (frame 0, channel 3), found 'nan' (NaN and infinity are not allowed)"),
    ("inf_value", sub(ROW1, "0 91 0 1 -inf 0 2 3 4\n"), "invalid", "20:10",
     "expected a number (frame 1, channel 4), found '-inf' (NaN and infinity are not allowed)"),
    ("infinity_word_value", sub(ROW1, "0 91 0 1 0 Infinity 2 3 4\n"), "invalid", "20:12",
     "found 'Infinity' (NaN and infinity are not allowed)"),
    ("hex_value", sub(ROW0, "0 0x5A 0 0 0 0 1 2 3\n"), "invalid", "19:3",
     "expected a number (frame 0, channel 1), found '0x5A'"),
    ("number_with_suffix", sub(ROW0, "0 90 0 0 0 0 1.5abc 2 3\n"), "invalid", "19:14",
     "expected a number (frame 0, channel 6), found '1.5abc'"),
    ("comma_decimal", sub(ROW0, "0 90,5 0 0 0 0 1 2 3\n"), "invalid", "19:3",
     "expected a number (frame 0, channel 1), found '90,5'"),
    ("double_sign", sub(ROW0, "0 90 0 0 0 0 1 +-2 3\n"), "invalid", "19:16",
     "expected a number (frame 0, channel 7), found '+-2'"),
    ("lone_minus", sub(ROW0, "0 90 0 0 0 0 1 2 -\n"), "invalid", "19:18",
     "expected a number (frame 0, channel 8), found '-'"),
    ("overflow_value", sub(ROW0, "0 1e999 0 0 0 0 1 2 3\n"), "invalid", "19:3",
     "expected a number (frame 0, channel 1), found '1e999'"),
    ("valid_header_garbage_motion", HEADER + "lorem ipsum dolor sit amet\nconsectetur\n",
     "invalid", "19:1", "expected a number (frame 0, channel 0), found 'lorem'"),
    ("trailing_garbage", BASE + "END OF FILE\n", "invalid", "21:1",
     "Frames: says 2 but the data has 3 rows"),
    ("nul_byte", sub(ROW0, "0 90 \x00 0 0 0 1 2 3\n"), "invalid", "19:6",
     "expected a number (frame 0, channel 2), found a NUL byte"),
    ("nul_byte_in_header", sub("\tOFFSET 0 0 0", "\tOFF\x00SET 0 0 0"), "invalid", "4:5",
     "expected 'OFFSET' in joint 'Hips', found a NUL byte"),
    ("nul_in_name", sub("JOINT Chest", "JOINT Ch\x00est"), "invalid", "6:10",
     "joint name contains a NUL byte"),
    ("control_char_name", sub("JOINT Chest", "JOINT Ch\x01est"), "invalid", "6:10",
     "joint name contains the control byte '\\x01', expected printable text"),
    ("invalid_utf8_name", sub("JOINT Chest", "JOINT Ch\xc3\x28est").encode("latin-1"), "invalid",
     "6:10", "joint name is not valid UTF-8 (byte '\\xC3')"),
    ("overlong_utf8_name", sub("JOINT Chest", "JOINT \xc0\xafChest").encode("latin-1"), "invalid",
     "6:8", "joint name is not valid UTF-8 (byte '\\xC0')"),
    ("utf8_surrogate_name", sub("JOINT Chest", "JOINT Chest\xed\xa0\x80").encode("latin-1"),
     "invalid", "6:13", "joint name is not valid UTF-8 (byte '\\xED')"),
    ("truncated_utf8_name", sub("JOINT Chest", "JOINT Chest\xe2\x82").encode("latin-1"),
     "invalid", "6:13", "joint name is not valid UTF-8 (byte '\\xE2')"),
    ("channels_huge", sub("CHANNELS 3 Zrotation", "CHANNELS 99999999999 Zrotation"), "invalid",
     "9:12", "expected a channel count from 0 to 6, found '99999999999'"),
    ("joint_inside_end_site", sub("\t\t\tOFFSET 0 5 0\n", "\t\t\tOFFSET 0 5 0\n\t\t\tJOINT Tip\n"),
     "invalid", "13:4", "expected '}' closing the End Site of joint 'Chest', found 'JOINT'"),
    ("offset_overflow", sub("\t\tOFFSET 0 5 0", "\t\tOFFSET 0 5e400 0"), "invalid", "8:12",
     "expected a number for the OFFSET's y, found '5e400'"),
    ("frame_time_hex_float", sub("0.0333333", "0x1p-5"), "invalid", "18:13",
     "expected a frame time in seconds after 'Frame Time:', found '0x1p-5'"),
    ("utf16_file", BASE.encode("utf-16-le").join([b"\xff\xfe", b""]), "invalid", "1:4",
     "expected 'HIERARCHY', found a NUL byte"),
    ("huge_declared_frames", sub("Frames: 2", "Frames: 1000000000"), "exhausted", "17:9",
     "Frames: 1000000000 exceeds the limit of 10000000 frames"),
    ("frames_count_overflow", sub("Frames: 2", "Frames: 99999999999999999999999999"), "exhausted",
     "17:9", "exceeds the limit of 10000000 frames"),
    ("nesting_too_deep", nested(300), "exhausted", "774:1",
     "nesting depth 257 exceeds the limit of 256"),
    # The rule for numbers (engine/numeric_limits.h): finite but outside |value| <= 1e9 or a
    # frame time outside 1e-4 .. 1e3 s. Each once poisoned a library's ranking with NaN or inf.
    ("value_near_max_double", sub(ROW0, "0 1.7e308 0 0 0 0 1 2 3\n"), "invalid", "19:3",
     "frame 0, channel 1: '1.7e308' is outside |value| <= 1e9"),
    ("value_near_min_double", sub(ROW1, "0 91 0 -1e308 0 0 2 3 4\n"), "invalid", "20:8",
     "frame 1, channel 3: '-1e308' is outside |value| <= 1e9"),
    ("root_position_1e160", sub(ROW0, "1e160 90 0 0 0 0 1 2 3\n"), "invalid", "19:1",
     "frame 0, channel 0: '1e160' is outside |value| <= 1e9"),
    ("root_position_1e200", sub(ROW1, "0 91 1e200 1 0 0 2 3 4\n"), "invalid", "20:6",
     "frame 1, channel 2: '1e200' is outside |value| <= 1e9"),
    ("value_just_over_limit", sub(ROW0, "1000000001 90 0 0 0 0 1 2 3\n"), "invalid", "19:1",
     "frame 0, channel 0: '1000000001' is outside |value| <= 1e9"),
    ("offset_1e200", sub("\t\tOFFSET 0 5 0", "\t\tOFFSET 0 1e200 0"), "invalid", "8:12",
     "OFFSET y '1e200' is outside |value| <= 1e9"),
    ("end_site_offset_huge", sub("\t\t\tOFFSET 0 5 0", "\t\t\tOFFSET -2e9 5 0"), "invalid",
     "12:11", "OFFSET x '-2e9' is outside |value| <= 1e9"),
    ("frame_time_1e-300", sub("0.0333333", "1e-300"), "invalid", "18:13",
     "frame time '1e-300' is outside 1e-4 .. 1e3 seconds"),
    ("frame_time_1e-320", sub("0.0333333", "1e-320"), "invalid", "18:13",
     "frame time '1e-320' is outside 1e-4 .. 1e3 seconds"),
    ("frame_time_too_long", sub("0.0333333", "10000"), "invalid", "18:13",
     "frame time '10000' is outside 1e-4 .. 1e3 seconds"),
]


def main():
    rows = ["file\tcode\tlocation\tmessage"]
    for name, content, code, loc, msg in CASES:
        data = content.encode("utf-8") if isinstance(content, str) else content
        fname = name + ".bvh"
        with open(os.path.join(HERE, fname), "wb") as f:
            f.write(data)
        assert "\t" not in msg and "\n" not in msg
        rows.append("\t".join([fname, code, loc, msg]))
    with open(os.path.join(HERE, "EXPECTED.tsv"), "w") as f:
        f.write("\n".join(rows) + "\n")
    print(len(CASES), "cases")


if __name__ == "__main__":
    main()

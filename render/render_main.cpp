// asmplan-render: the render stage as a command. Thin: parse, validate, run, map errors to exit codes.
#include "core/error.h"
#include "core/stage_main.h"
#include "render/render.h"

#include <CLI/CLI.hpp>

#include <clocale>
#include <cstdio>
#include <exception>
#include <regex>

int main(int argc, char** argv) {
  std::setlocale(LC_ALL, "C");
  using namespace asmplan;
  render::RenderSettings s;
  std::string size = "1280x960";
  bool no_captions = false, quiet = false, verbose = false;
  CLI::App app{
      "asmplan-render: draw the assembly plan as pictures, offscreen (OSMesa, no display needed).\n"
      "\n"
      "Reads OUT/assembly.json, OUT/meshes.bin (asmplan-import) and OUT/plan.json (asmplan-plan) and writes\n"
      "  OUT/steps/step-NNN.png  one per plan step: the subassembly built so far in grey, the moving\n"
      "                          subassembly in blue, drawn back along its insertion path, a red arrow\n"
      "                          for the insertion direction, an amber glyph along the tool axis when the\n"
      "                          step uses a tool, a green C-clamp around each part the step's subassembly\n"
      "                          needs held (plan.json steps[].hold, docs/stability.md), and a caption\n"
      "                          (step, parts, direction, fastener, tool; a last line \"needs holding: ...\"\n"
      "                          naming the held parts);\n"
      "  OUT/exploded.png        the hierarchical exploded view of the assembly tree, its parts named\n"
      "                          (the 40 largest; not with --no-labels);\n"
      "  OUT/assembled.png       the assembled product;\n"
      "  OUT/steps.glb           every part and step for the report's 3D viewer (glTF, metres: mm x 0.001).\n"
      "All step pictures share one three-quarter camera from the up side unless --best-view is given.\n"
      "The new steps/ folder replaces the old one as a whole; on failure the old images are removed.\n"
      "The same input gives the same bytes on the same machine.\n"
      "\n"
      "Exit codes: 0 ok; 2 bad input (missing or mismatched files, a plan naming unknown parts, an\n"
      "unwritable OUT, no OSMesa context, no caption font); 64 bad command line; 70 internal error.\n"
      "\n"
      "Example:\n"
      "  asmplan-render work --size 1280x960 -v && ls work/steps",
      "asmplan-render"};
  app.add_option("OUT", s.work_dir, "work directory holding assembly.json, meshes.bin and plan.json")->required();
  app.add_option("--size", size, "picture size WIDTHxHEIGHT in pixels (default 1280x960)")
      ->check([](const std::string& v) {
        int w = 0, h = 0;
        if (!std::regex_match(v, std::regex("[0-9]{1,5}x[0-9]{1,5}")) || std::sscanf(v.c_str(), "%dx%d", &w, &h) != 2)
          return std::string("expected WIDTHxHEIGHT, e.g. 1280x960");
        if (w < 16 || h < 16 || w > 8192 || h > 8192) return std::string("width and height must be 16..8192 pixels");
        return std::string();
      });
  app.add_flag("--no-captions", no_captions, "no caption band (and no font needed)");
  app.add_flag("--best-view", s.best_view,
               "per step, choose the view (of 8 candidates) in which the moving part and its mating faces\n"
               "cover the most pixels, measured with an ID buffer");
  bool no_labels = false;
  app.add_flag("--no-labels", no_labels,
               "no part names on OUT/exploded.png (by default the 40 largest parts are labelled)");
  bool no_glb = false;
  app.add_flag("--no-glb", no_glb, "no OUT/steps.glb (the 3D viewer's parts and steps, glTF in metres)");
  app.add_flag("-q,--quiet", quiet, "no progress on stderr");
  app.add_flag("-v,--verbose", verbose, "per-image times, the OpenGL renderer and the font on stderr");
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;   // --help: 0
  std::sscanf(size.c_str(), "%dx%d", &s.width, &s.height);
  s.captions = !no_captions;
  s.glb = !no_glb;
  s.labels = !no_labels;
  s.verbosity = quiet ? 0 : verbose ? 2 : 1;
  return stage_main("asmplan-render", [&] {
    render::render_work_dir(s);
    return kExitOk;
  });
}

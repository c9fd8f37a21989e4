// Writes the tests' shell phantom as a MetaImage file, the input of the find_package
// example test: WriteAmbientFieldPhantom OUTPUT.mha [N]
#include "AmbientFieldTestUtilities.h"

#include "vtkMetaImageWriter.h"

int main(int argc, char* argv[])
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s OUTPUT.mha [N (default 48)]\n", argv[0]);
    return 2;
  }
  const int n = argc > 2 ? std::atoi(argv[2]) : 48;
  if (n < 4 || n > 512)
  {
    std::fprintf(stderr, "N must be 4 to 512, not %d\n", n);
    return 2;
  }
  vtkNew<vtkMetaImageWriter> writer;
  writer->SetInputData(shadowless_test::MakeShellPhantom(n));
  writer->SetFileName(argv[1]);
  writer->Write();
  if (writer->GetErrorCode())
  {
    std::fprintf(stderr, "%s: could not write it\n", argv[1]);
    return 1;
  }
  std::printf("wrote %s (%d^3 float)\n", argv[1], n);
  return 0;
}

# alongside-sim --study degradation. Rerun in this folder with
#   gnuplot -e "outdir='.'" degradation.gp
if (!exists("outdir")) outdir = '/work/main/docs/results/degradation'
do for [fmt in "png svg"] {
  reset
  set datafile separator ","
  if (fmt eq "png") {
    set terminal pngcairo size 1200,900 enhanced font "DejaVu Sans,11"
  } else {
    set terminal svg size 1200,900 dynamic enhanced font "DejaVu Sans,11" background rgb "white"
  }
  set output outdir."/degradation.".fmt
  set linetype 1 lc rgb "#0072B2" lw 2 pt 7
  set linetype 2 lc rgb "#D55E00" lw 2 pt 5
  set linetype 3 lc rgb "#009E73" lw 2 pt 9
  set linetype 4 lc rgb "#CC79A7" lw 2 pt 11
  set linetype 5 lc rgb "#56B4E9" lw 2 pt 13
  set linetype 6 lc rgb "#E69F00" lw 2 pt 15
  set grid
  set logscale y
  set format y "10^{%T}"
  set multiplot layout 2,2 title "Degradation: steady-state position error, median and min-max over the seeds"
  unset key
  unset logscale x
  set xlabel "leader reports lost (%), 10 Hz (solid: independent, dashed: 1 s bursts)"
  set ylabel "steady RMS |p − p_r| (m)"
  plot outdir.'/csv/bernoulli_t5.1.csv' using ($1*100):2:3:4 with yerrorlines lt 1 title 't5.1 observer_controller, state', \
       outdir.'/csv/gilbert_elliott_t5.1.csv' using ($1*100):2:3:4 with yerrorlines lt 1 dt 2 title 't5.1 observer_controller, state, bursts', \
       outdir.'/csv/bernoulli_t5.2.csv' using ($1*100):2:3:4 with yerrorlines lt 2 title 't5.2 virtual_vehicle, state', \
       outdir.'/csv/gilbert_elliott_t5.2.csv' using ($1*100):2:3:4 with yerrorlines lt 2 dt 2 title 't5.2 virtual_vehicle, state, bursts', \
       outdir.'/csv/bernoulli_t3.3.csv' using ($1*100):2:3:4 with yerrorlines lt 3 title 't3.3 observer_controller, output', \
       outdir.'/csv/gilbert_elliott_t3.3.csv' using ($1*100):2:3:4 with yerrorlines lt 3 dt 2 title 't3.3 observer_controller, output, bursts'
  set key top left font ",9" noenhanced
  set logscale x
  set xlabel "report period (s), lossless"
  set ylabel "steady RMS |p − p_r| (m)"
  plot outdir.'/csv/report_period_t5.1.csv' using 1:2:3:4 with yerrorlines lt 1 title 't5.1 observer_controller, state', \
       outdir.'/csv/report_period_t5.2.csv' using 1:2:3:4 with yerrorlines lt 2 title 't5.2 virtual_vehicle, state', \
       outdir.'/csv/report_period_t3.3.csv' using 1:2:3:4 with yerrorlines lt 3 title 't3.3 observer_controller, output'
  unset arrow 1
  unset key
  unset logscale x
  set xlabel "leader reports lost (%), 10 Hz (solid: independent, dashed: 1 s bursts)"
  set ylabel "steady max |p − p_r| (m)"
  plot outdir.'/csv/bernoulli_t5.1.csv' using ($1*100):5:6:7 with yerrorlines lt 1 title 't5.1 observer_controller, state', \
       outdir.'/csv/gilbert_elliott_t5.1.csv' using ($1*100):5:6:7 with yerrorlines lt 1 dt 2 title 't5.1 observer_controller, state, bursts', \
       outdir.'/csv/bernoulli_t5.2.csv' using ($1*100):5:6:7 with yerrorlines lt 2 title 't5.2 virtual_vehicle, state', \
       outdir.'/csv/gilbert_elliott_t5.2.csv' using ($1*100):5:6:7 with yerrorlines lt 2 dt 2 title 't5.2 virtual_vehicle, state, bursts', \
       outdir.'/csv/bernoulli_t3.3.csv' using ($1*100):5:6:7 with yerrorlines lt 3 title 't3.3 observer_controller, output', \
       outdir.'/csv/gilbert_elliott_t3.3.csv' using ($1*100):5:6:7 with yerrorlines lt 3 dt 2 title 't3.3 observer_controller, output, bursts'
  set logscale x
  set xlabel "report period (s), lossless"
  set ylabel "steady max |p − p_r| (m)"
  set arrow 1 from graph 0, first 1 to graph 1, first 1 nohead dt 3 lc rgb "black"
  plot outdir.'/csv/report_period_t5.1.csv' using 1:5:6:7 with yerrorlines lt 1 title 't5.1 observer_controller, state', \
       outdir.'/csv/report_period_t5.2.csv' using 1:5:6:7 with yerrorlines lt 2 title 't5.2 virtual_vehicle, state', \
       outdir.'/csv/report_period_t3.3.csv' using 1:5:6:7 with yerrorlines lt 3 title 't3.3 observer_controller, output'
  unset arrow 1
  unset multiplot
  unset output
}

set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/mt10-study/report/ablation_masks_eta_max.png"
set title "suite mean vs masks.eta_max"
set xlabel "masks.eta_max (eta_max, upper bound of alpha_t)"
set ylabel "suite mean"
set key outside right
set grid
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
plot "results/mt10-study/report/ablation_masks_eta_max.dat" index 0 using 1:2:3 with yerrorlines lt 1 title "harmodt-f"
